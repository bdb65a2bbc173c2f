"""The study report: validation against the study, sweep Pareto fronts, engine-size trends, regen share.

Inputs are the vehicles' tables (``hil validate``'s ``evaluate``) and sweep
directories (``hil sweep --out DIR``); output is ``report.md`` with PNG
figures beside it. Figures need matplotlib.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hil.errors import HilError
from hil.study.sweep import flatten
from hil.study.validation import Comparison, compare

#: the first of these a table has is its energy axis (plug-ins: UF-weighted total; cars: fuel; BEV: AC)
ENERGY_KEYS = ("combined.total_wh_per_km", "combined.fuel_wh_per_km", "combined.grid_ac_wh_per_km")
ACCEL_KEY, GHG_KEY, RANGE_KEY = "performance.zero_to_60_s", "combined.wtw_ghg_g_per_km", "combined.range_km"
#: the validation figure's marker of a one-sided limit (a lower bound: passes to the right)
ONE_SIDED_MARKER = ">"


#: metric-name suffix → unit (the results contract names a metric with its unit last)
UNITS = (("_wh_per_km", "Wh/km"), ("_g_per_km", "g/km"), ("_kph", "km/h"), ("_pct", "%"), ("_kw", "kW"),
         ("_km", "km"), ("_s", "s"), ("mpgge", "mpgge"))


def metric_label(key: str) -> str:
    """An axis name from a metric key: ``combined.fuel_wh_per_km`` → ``combined fuel (Wh/km)``,
    ``set.engine.scale`` → ``engine.scale``."""
    if key.startswith("set."):
        return key[len("set."):]
    section, _, metric = key.rpartition(".")
    for suffix, unit in UNITS:
        if metric.endswith(suffix):
            name = metric[: -len(suffix)].replace("_", " ").strip() or metric.replace("_", " ")
            text = f"{section + ' ' if section else ''}{name} ({unit})"
            for word, spelt in (("zero to 60", "0–60 mph"), ("wtw ghg", "WTW GHG"), ("dc", "DC"), ("ac", "AC")):
                text = re.sub(rf"\b{word}\b", spelt, text)
            return text
    return key.replace("_", " ")


def _point_label(row: Mapping[str, Any]) -> str:
    return ", ".join(f"{k[len('set.'):].rsplit('.', 1)[-1]}={v:g}" if isinstance(v, (int, float)) else f"{k}={v}"
                     for k, v in row.items() if k.startswith("set."))


def pareto_front(points: Sequence[tuple[float, float]], maximise_x: bool = False) -> list[int]:
    """Indices of the points no other point beats on both axes (y minimised; x minimised unless told)."""
    sign = -1.0 if maximise_x else 1.0
    front = []
    for i, (x, y) in enumerate(points):
        beaten = any(sign * x2 <= sign * x and y2 <= y and (x2, y2) != (x, y) for x2, y2 in points)
        if not beaten:
            front.append(i)
    return front


def load_sweep(directory: str | Path) -> list[dict[str, Any]]:
    path = Path(directory) / "results.json"
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise HilError(f"--sweep {directory}: no readable sweep results ({path}: {exc})") from None


def sweep_vehicle(directory: str | Path) -> str | None:
    """The vehicle a ``hil sweep --out`` directory varied (its ``sweep.json``), if it says."""
    try:
        return json.loads((Path(directory) / "sweep.json").read_text()).get("vehicle")
    except (OSError, json.JSONDecodeError, AttributeError):
        return None


def _energy_key(row: Mapping[str, Any]) -> str | None:
    return next((k for k in ENERGY_KEYS if isinstance(row.get(k), (int, float))), None)


def _figure():
    try:
        import matplotlib
    except ImportError:
        raise HilError("hil report needs matplotlib (pip install 'powertrain-hil[all]')") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(plt, fig, out: Path) -> None:
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_validation(rows: Mapping[str, list[Comparison]], out: Path) -> None:
    """Ours / study for every compared value, one row of dots per vehicle, coloured by its tolerance;
    a one-sided limit (``_min``: at least the study's value) is a triangle, as its distance is no error."""
    plt = _figure()
    from matplotlib.lines import Line2D

    fig, ax = plt.subplots(figsize=(8, 0.5 * len(rows) + 2.0))
    for y, (name, comparisons) in enumerate(rows.items()):
        for ok, colour, label in ((True, "tab:green", "within its tolerance"), (False, "tab:red", "outside it")):
            for one_sided, marker in ((False, "o"), (True, ONE_SIDED_MARKER)):
                ratios = [100.0 * (c.ours / c.study - 1) for c in comparisons
                          if c.ours is not None and c.study and c.ok == ok and c.one_sided == one_sided]
                ax.scatter(ratios, [y] * len(ratios), color=colour, marker=marker, s=18 if marker == "o" else 30,
                           label=label if y == 0 and not one_sided else None)
    ax.axvspan(-5, 5, color="0.9", zorder=0, label="±5 % (the tolerance of most rows)")
    handles, labels = ax.get_legend_handles_labels()
    if any(c.one_sided for comparisons in rows.values() for c in comparisons):
        handles.append(Line2D([], [], ls="none", marker=ONE_SIDED_MARKER, color="0.35", ms=6))
        labels.append("one-sided limit (at least the study's value; green at any distance above)")
    ax.set_yticks(range(len(rows)), list(rows))
    ax.set_xlabel("ours against the study (%)")
    ax.set_title(f"Validation against the study: {len(rows)} vehicles, every compared value")
    ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.12 - 0.3 / max(len(rows), 1)), ncol=2,
              fontsize=8)
    _save(plt, fig, out)


def plot_pareto(label: str, rows: list[dict[str, Any]], out: Path, vehicle: str | None = None) -> bool:
    """Energy vs 0–60 and GHG vs range of a sweep's points, each labelled with its values, the
    non-dominated ones joined."""
    energy = _energy_key(rows[0]) if rows else None
    panels = [(ACCEL_KEY, energy, False), (RANGE_KEY, GHG_KEY, True)]
    panels = [p for p in panels if p[1] and all(isinstance(r.get(p[0]), (int, float)) and
                                                isinstance(r.get(p[1]), (int, float)) for r in rows)]
    if not panels:
        return False
    plt = _figure()
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.4), squeeze=False)
    for ax, (xk, yk, maximise_x) in zip(axes[0], panels):
        pts = [(r[xk], r[yk]) for r in rows]
        front = sorted(pareto_front(pts, maximise_x), key=lambda i: pts[i][0])
        ax.scatter(*zip(*pts), color="0.6", label="sweep points")
        ax.plot([pts[i][0] for i in front], [pts[i][1] for i in front], "o-", color="tab:red",
                label="Pareto front (" + ("longer range" if maximise_x else "quicker") + " and less)")
        if len(rows) <= 30:
            for r, (x, y) in zip(rows, pts):
                ax.annotate(_point_label(r), (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.set_xlabel(metric_label(xk))
        ax.set_ylabel(metric_label(yk))
        ax.legend(fontsize=8)
    varied = ", ".join(k[len("set."):] for k in rows[0] if k.startswith("set."))
    fig.suptitle(f"{vehicle or 'sweep'}: {len(rows)} points varying {varied} ({label})")
    _save(plt, fig, out)
    return True


def plot_trend(label: str, key: str, rows: list[dict[str, Any]], out: Path, vehicle: str | None = None) -> bool:
    """Per-cycle energy and 0–60 against one varied key (the study's engine-sizing figure)."""
    xs = [r.get(f"set.{key}") for r in rows]
    energy = _energy_key(rows[0]) if rows else None
    if not energy or not all(isinstance(x, (int, float)) for x in xs):
        return False
    metric = energy.split(".", 1)[1]
    series = {c: [r.get(f"{c}.{metric}") for r in rows] for c in ("udds", "hwfet", "us06", "combined")}
    series = {c: v for c, v in series.items() if all(isinstance(y, (int, float)) for y in v)}
    plt = _figure()
    fig, ax = plt.subplots(figsize=(6.5, 4.4))
    order = sorted(range(len(xs)), key=lambda i: xs[i])
    for cycle, ys in series.items():
        ax.plot([xs[i] for i in order], [ys[i] for i in order], "o-", label=cycle)
    ax.set_xlabel(key)
    ax.set_ylabel(metric_label(metric))
    handles, labels = ax.get_legend_handles_labels()
    if all(isinstance(r.get(ACCEL_KEY), (int, float)) for r in rows):
        ax2 = ax.twinx()
        ax2.plot([xs[i] for i in order], [rows[i][ACCEL_KEY] for i in order], "k--", label="0–60 mph (right axis)")
        ax2.set_ylabel(metric_label(ACCEL_KEY))
        h2, l2 = ax2.get_legend_handles_labels()
        handles, labels = handles + h2, labels + l2
    ax.legend(handles, labels, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=len(labels))
    ax.set_title(f"{vehicle or 'sweep'}: {metric_label(metric)} against {key} ({label})")
    _save(plt, fig, out)
    return True


def regen_share(table: Mapping[str, Any]) -> dict[str, float]:
    """Per cycle: regenerated energy over the braking energy at the wheels (%), where the table has both."""
    out = {}
    for cycle, row in table.items():
        if isinstance(row, Mapping) and row.get("regen_recovered_wh_per_km") and row.get("braking_wh_per_km"):
            out[cycle] = 100.0 * row["regen_recovered_wh_per_km"] / abs(row["braking_wh_per_km"])
    return out


def plot_regen(shares: Mapping[str, Mapping[str, float]], out: Path) -> None:
    plt = _figure()
    fig, ax = plt.subplots(figsize=(6, 4))
    names = list(shares)
    cycles = sorted({c for s in shares.values() for c in s})
    width = 0.8 / max(len(cycles), 1)
    for j, cycle in enumerate(cycles):
        ax.bar([i + j * width for i in range(len(names))], [shares[n].get(cycle, 0.0) for n in names],
               width, label=cycle)
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(names))], names)
    ax.set_ylabel("regen recovered / braking energy (%)")
    ax.set_title("Share of the braking energy at the wheels recovered by regen")
    ax.legend(title="cycle")
    _save(plt, fig, out)


def comparisons(targets: Mapping[str, Any], tables: Mapping[str, Mapping[str, Any]]) -> dict[str, list[Comparison]]:
    return {name: compare(targets[name], table) for name, table in tables.items() if name in targets}


def sweep_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The successful points of a sweep as flat rows (``set.KEY`` for the overrides)."""
    return [{**{f"set.{k}": v for k, v in r["overrides"].items()}, **flatten(r["results"])}
            for r in records if r.get("status") == "ok"]
