"""Our results against the study's (docs/targets.yaml), with the tolerance rules stated there.

Relative error within the vehicle's ``tolerance`` unless the metric has its
own rule: ``idle_pct`` ±1 point, ``zero_to_60_s`` ±0.5 s, a key ending in
``_min`` is a lower bound on the metric without the suffix.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from hil.errors import HilError
from hil.paths import TARGETS

ABSOLUTE = {"idle_pct": 1.0, "zero_to_60_s": 0.5}


@dataclass(frozen=True)
class Comparison:
    section: str
    metric: str
    study: float
    ours: float | None
    rule: str
    ok: bool

    @property
    def one_sided(self) -> bool:
        """A lower bound (a ``_min`` key): any value at or above the study's passes, however far."""
        return self.rule.startswith(">=")

    @property
    def error(self) -> str:
        if self.ours is None:
            return "missing"
        if self.metric in ABSOLUTE:
            return f"{self.ours - self.study:+.2f}"
        if self.one_sided:
            return ""
        return f"{100.0 * (self.ours - self.study) / abs(self.study):+.2f} %"


def load_targets(path: Path = TARGETS) -> dict[str, Any]:
    try:
        return yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise HilError(f"{path}: cannot read targets: {exc}") from None


def _lookup(ours: Mapping[str, Any], section: tuple[str, ...], metric: str) -> float | None:
    node: Any = ours
    for key in (*section, metric):
        if not isinstance(node, Mapping) or key not in node:
            return None
        node = node[key]
    return float(node) if isinstance(node, (int, float)) else None


def compare(target: Mapping[str, Any], ours: Mapping[str, Any], section: tuple[str, ...] = (),
            tolerance: float | None = None) -> list[Comparison]:
    """Every leaf of a targets.yaml entry against the same path in our table."""
    tolerance = target.get("tolerance", tolerance)
    rows: list[Comparison] = []
    for key, ref in target.items():
        if key == "tolerance":
            continue
        if isinstance(ref, Mapping):
            rows += compare(ref, ours, (*section, key), tolerance)
            continue
        name = ".".join(section)
        if key.endswith("_min"):
            metric = key[:-4]
            value = _lookup(ours, section, metric)
            rows.append(Comparison(name, metric, ref, value, f">= {ref:g}", value is not None and value >= ref))
        elif key in ABSOLUTE:
            value = _lookup(ours, section, key)
            band = ABSOLUTE[key]
            rows.append(Comparison(name, key, ref, value, f"±{band:g}",
                                   value is not None and abs(value - ref) <= band))
        else:
            value = _lookup(ours, section, key)
            ok = value is not None and abs(value - ref) <= tolerance * abs(ref)
            rows.append(Comparison(name, key, ref, value, f"±{100 * tolerance:g} %", ok))
    return rows
