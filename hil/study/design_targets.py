"""A vehicle's table against the study's design targets (docs/design_targets.yaml).

``load()`` reads and checks the targets; ``verdict(table, design)`` is pure: it
finds the kind of vehicle from the table's shape (plug-in, fuelled, electric;
none: no powertrain), reads each target's value from the kind's source path(s)
and judges it. The margin is how far the value is on the good side of the limit
(negative: short of it), in the target's unit and in % of the limit. The
renderers (``text_lines``, ``markdown_lines``, ``as_json``) serve ``hil
targets``, ``hil validate`` and ``hil report`` alike.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from hil.errors import HilError
from hil.paths import DESIGN_TARGETS, ROOT

SENSES = {"below": "<", "above": ">"}
MET, NOT_MET, NOT_COMPUTED, NOT_MODELLED, NOT_APPLICABLE = "met", "NOT MET", "not computed", "not modelled", "n/a"


@dataclass(frozen=True)
class Target:
    key: str
    label: str
    unit: str
    sense: str | None  # "below" | "above"; None: not modelled
    limit: float | None
    text: str  # the target as the study states it, e.g. "< 370 Wh/km"


@dataclass(frozen=True)
class Kind:
    name: str
    when: str  # dotted path whose presence in a table makes it this kind
    sources: Mapping[str, tuple[str, ...]]  # target key -> paths, summed


@dataclass(frozen=True)
class DesignTargets:
    targets: tuple[Target, ...]
    kinds: tuple[Kind, ...]


@dataclass(frozen=True)
class Check:
    """One target judged: ``status`` is met, NOT MET, not computed, not modelled or n/a."""
    target: Target
    status: str
    value: float | None = None
    source: str | None = None
    margin: float | None = None  # in target.unit, > 0 on the good side of the limit
    margin_pct: float | None = None  # margin / limit, %

    @property
    def met(self) -> bool | None:
        """True/False when judged; None when there is nothing to judge (not computed/modelled, n/a)."""
        return {MET: True, NOT_MET: False}.get(self.status)


@dataclass(frozen=True)
class Verdict:
    kind: str | None  # None: no powertrain (the glider), every check n/a
    checks: tuple[Check, ...]

    @property
    def summary(self) -> str:
        judged = [c for c in self.checks if c.met is not None]
        return NOT_APPLICABLE if self.kind is None else f"{sum(c.met for c in judged)} of {len(judged)}"


def _fail(path: Path, key: str, expected: str):
    raise HilError(f"{path}: {key}: expected {expected}")


def _target(path: Path, key: str, raw: Any) -> Target:
    if not isinstance(raw, Mapping) or not isinstance(raw.get("label"), str):
        _fail(path, f"targets.{key}", "a mapping with a label")
    if raw.get("not_modelled") is True:
        if set(raw) != {"label", "not_modelled", "target"} or not isinstance(raw["target"], str):
            _fail(path, f"targets.{key}", "label, not_modelled: true and target (text) only")
        return Target(key, raw["label"], "", None, None, raw["target"])
    if set(raw) != {"label", "unit", "sense", "limit"}:
        _fail(path, f"targets.{key}", f"keys label, unit, sense, limit (got {', '.join(map(str, raw))})")
    if raw["sense"] not in SENSES:
        _fail(path, f"targets.{key}.sense", "below or above")
    if isinstance(raw["limit"], bool) or not isinstance(raw["limit"], (int, float)) or raw["limit"] == 0:
        _fail(path, f"targets.{key}.limit", "a non-zero number")
    limit = float(raw["limit"])
    return Target(key, raw["label"], str(raw["unit"]), raw["sense"], limit,
                  f"{SENSES[raw['sense']]} {limit:g} {raw['unit']}")


def _kind(path: Path, i: int, raw: Any, modelled: set[str]) -> Kind:
    where = f"kinds[{i}]"
    if not isinstance(raw, Mapping) or set(raw) != {"name", "when", "sources"}:
        _fail(path, where, "a mapping with name, when, sources")
    sources = raw["sources"]
    if not isinstance(sources, Mapping) or set(sources) != modelled:
        _fail(path, f"{where}.sources", f"a path for each modelled target: {', '.join(sorted(modelled))}")
    paths = {}
    for key, p in sources.items():
        p = [p] if isinstance(p, str) else p
        if not isinstance(p, list) or not p or not all(isinstance(x, str) and x for x in p):
            _fail(path, f"{where}.sources.{key}", "a dotted path or a list of them")
        paths[key] = tuple(p)
    return Kind(str(raw["name"]), str(raw["when"]), paths)


def load(path: Path = DESIGN_TARGETS) -> DesignTargets:
    """The design targets file, checked: errors name the file and the key."""
    try:
        raw = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise HilError(f"{path}: cannot read design targets: {exc}") from None
    if not isinstance(raw, Mapping) or set(raw) != {"targets", "kinds"}:
        _fail(path, "top level", "a mapping with targets and kinds")
    if not isinstance(raw["targets"], Mapping) or not raw["targets"]:
        _fail(path, "targets", "a mapping of targets")
    if not isinstance(raw["kinds"], list) or not raw["kinds"]:
        _fail(path, "kinds", "a list of kinds")
    targets = tuple(_target(path, str(k), v) for k, v in raw["targets"].items())
    modelled = {t.key for t in targets if t.sense}
    return DesignTargets(targets, tuple(_kind(path, i, k, modelled) for i, k in enumerate(raw["kinds"])))


_ABSENT = object()


def _node(table: Mapping[str, Any], dotted: str) -> Any:
    node: Any = table
    for key in dotted.split("."):
        if not isinstance(node, Mapping) or key not in node:
            return _ABSENT
        node = node[key]
    return node


def lookup(table: Mapping[str, Any], dotted: str) -> float | None:
    """The number at ``a.b.c`` in a nested table; None if absent or not a finite number."""
    node = _node(table, dotted)
    if isinstance(node, bool) or not isinstance(node, (int, float)) or node != node or abs(node) == float("inf"):
        return None
    return float(node)


def _judge(target: Target, value: float | None, source: str) -> Check:
    if value is None:
        return Check(target, NOT_COMPUTED, source=source)
    margin = target.limit - value if target.sense == "below" else value - target.limit
    return Check(target, MET if margin > 0 else NOT_MET, value, source, margin, 100.0 * margin / abs(target.limit))


def verdict(table: Mapping[str, Any], design: DesignTargets) -> Verdict:
    """Every target of ``design`` judged on one vehicle's ``hil table --json`` table."""
    kind = next((k for k in design.kinds if _node(table, k.when) is not _ABSENT), None)
    checks = []
    for t in design.targets:
        if kind is None:
            checks.append(Check(t, NOT_APPLICABLE))
        elif t.sense is None:
            checks.append(Check(t, NOT_MODELLED))
        else:
            paths = kind.sources[t.key]
            values = [lookup(table, p) for p in paths]
            checks.append(_judge(t, None if None in values else sum(values), " + ".join(paths)))
    return Verdict(kind.name if kind else None, tuple(checks))


# --- rendering -------------------------------------------------------------------------------------------

def as_json(verdicts: Mapping[str, Verdict]) -> dict[str, dict[str, dict[str, Any]]]:
    """``{vehicle: {target: {value, limit, sense, unit, met, status, margin, margin_pct, source}}}``."""
    return {name: {c.target.key: {"value": c.value, "limit": c.target.limit, "sense": c.target.sense,
                                  "unit": c.target.unit, "met": c.met, "status": c.status, "margin": c.margin,
                                  "margin_pct": c.margin_pct, "source": c.source}
                   for c in v.checks} for name, v in verdicts.items()}


def _value_cell(c: Check) -> str:
    return f"{c.value:.4g} {c.status}" if c.value is not None else ("—" if c.status == NOT_COMPUTED else c.status)


def _margin_cell(c: Check) -> str:
    if c.margin is None:
        return ""
    return f"{c.margin:+.3g} ({c.margin_pct:+.{1 if abs(c.margin_pct) < 10 else 0}f} %)"


def _targets(verdicts: Mapping[str, Verdict]) -> list[Target]:
    return [c.target for c in next(iter(verdicts.values())).checks] if verdicts else []


def _grid(verdicts: Mapping[str, Verdict]) -> list[tuple[str, list[str]]]:
    """Rows of (label, one cell per vehicle): kind, then each target's value and margin, then the count met."""
    vs = list(verdicts.values())
    rows = [("kind", [v.kind or NOT_APPLICABLE for v in vs])]
    for i, t in enumerate(_targets(verdicts)):
        rows.append((f"{t.key} {t.text}", [_value_cell(v.checks[i]) for v in vs]))
        if t.sense:
            rows.append(("  margin", [_margin_cell(v.checks[i]) for v in vs]))
    return rows + [("targets met", [v.summary for v in vs])]


def markdown_lines(verdicts: Mapping[str, Verdict]) -> list[str]:
    """The verdict as a Markdown table: one row per target, one column per vehicle (NOT MET in bold)."""
    vs = list(verdicts.values())

    def cell(c: Check) -> str:
        text = _value_cell(c).replace(NOT_MET, f"**{NOT_MET}**")
        return text + (f", {_margin_cell(c)}" if c.margin is not None else "")
    rows = [("target", list(verdicts)), ("kind", [v.kind or NOT_APPLICABLE for v in vs])]
    rows += [(f"{t.label} {t.text}", [cell(v.checks[i]) for v in vs]) for i, t in enumerate(_targets(verdicts))]
    rows.append(("targets met", [v.summary for v in vs]))
    lines = ["| " + " | ".join([label, *cells]) + " |" for label, cells in rows]
    return [lines[0], "|---" * (len(vs) + 1) + "|", *lines[1:]]


def markdown_section(tables: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """A "Design targets" Markdown section judging every table with a powertrain (hil validate, hil report)."""
    design = load()
    verdicts = {n: v for n, t in tables.items() if (v := verdict(t, design)).kind is not None}
    lines = ["## Design targets", "",
             f"The design targets of docs/vehicles.md (`{DESIGN_TARGETS.relative_to(ROOT)}`), as `hil targets --all` "
             "prints them: the value, met or **NOT MET**, and the margin past the limit (negative: short of it) in "
             "the unit and in % of the limit. Energy, GHG and range are combined-cycle figures; plug-ins: energy "
             "and GHG UF-weighted, range = CD + CS range; the BEV's energy is its grid AC energy. "
             "— = not computed.", ""]
    return lines + (markdown_lines(verdicts) if verdicts else ["No vehicle with a powertrain."]) + [""]


def text_lines(verdicts: Mapping[str, Verdict], width: int = 100) -> list[str]:
    """The verdict as aligned text, vehicles as columns, wrapped into blocks of at most ``width`` characters."""
    grid = _grid(verdicts)
    names = list(verdicts)
    label_w = max(len(label) for label, _ in grid)
    col_w = [max(len(names[j]), *(len(cells[j]) for _, cells in grid)) for j in range(len(names))]
    blocks: list[list[int]] = [[]]
    for j, w in enumerate(col_w):
        used = label_w + sum(col_w[k] + 2 for k in blocks[-1])
        if blocks[-1] and used + w + 2 > width:
            blocks.append([])
        blocks[-1].append(j)
    lines: list[str] = []
    for block in blocks:
        if lines:
            lines.append("")
        lines.append(f"{'':<{label_w}}" + "".join(f"  {names[j]:>{col_w[j]}}" for j in block))
        for label, cells in grid:
            lines.append((f"{label:<{label_w}}" + "".join(f"  {cells[j]:>{col_w[j]}}" for j in block)).rstrip())
    return lines + ["", *LEGEND]


LEGEND = ("energy, ghg, range: combined cycle (plug-ins: energy and ghg UF-weighted, range = CD + CS);",
          "margin: how far past the limit on the good side (negative: short of it), unit and % of the limit;",
          "met needs a value strictly past the limit; — = not in the table (never met).")
