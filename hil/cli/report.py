"""``hil report [NAME...] [--sweep DIR ...] --out report/``: the study report, Markdown with PNG figures.

Sections: validation against the study, the design-targets verdict (as `hil targets`), sweeps, regen.
"""

from __future__ import annotations

import os
from datetime import date
from pathlib import Path

from hil import __version__
from hil.study import design_targets, report
from hil.errors import HilError
from hil.study.pool import worker_pool
from hil.study.tables import compute_table
from hil.study.validation import load_targets
from hil.vehicles import load_vehicle, vehicle_names


def add_subparser(sub) -> None:
    p = sub.add_parser("report", help="the study report: validation, sweep Pareto fronts, trends (Markdown + PNG)")
    p.add_argument("vehicles", nargs="*", metavar="NAME",
                   help="vehicles to evaluate (default: the swept vehicles with --sweep, else every shipped "
                        "vehicle the study has results for)")
    p.add_argument("--all", action="store_true",
                   help="with --sweep: also evaluate every shipped vehicle the study has results for (slow)")
    p.add_argument("--sweep", action="append", default=[], metavar="DIR", help="a `hil sweep --out` directory")
    p.add_argument("--out", default="report", metavar="DIR", help="output directory (default: report/)")
    p.add_argument("--force", action="store_true", help="replace a file that is in the way at --out")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="vehicles evaluated in parallel")
    p.set_defaults(func=_do_report)


def _do_report(args) -> int:
    out = Path(args.out)
    in_the_way = out.exists() and not out.is_dir()
    if in_the_way and not args.force:
        raise HilError(f"--out {out}: a file, not a directory (the report is a directory of report.md and "
                       "PNGs): pass --force to replace the file, or name another --out")
    targets = load_targets()
    names = args.vehicles or _default_vehicles(args, targets)
    for name in names:
        load_vehicle(name)  # a bad name fails before any work
    sweeps = {Path(d).name: (report.sweep_rows(report.load_sweep(d)), report.sweep_vehicle(d)) for d in args.sweep}
    if in_the_way:  # --force, once every input has been checked
        out.unlink()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HilError(f"--out {out}: cannot make the directory: {exc.strerror}") from None
    with worker_pool(args.jobs) as pool:
        tables = dict(zip(names, pool.map(compute_table, names)))  # the tables alone: no forward runs
    lines = [f"# powertrain-hil study report", "",
             f"powertrain-hil {__version__}, {date.today().isoformat()}: every figure is a lockstep run over CAN.", ""]
    lines += _validation_section(targets, tables, out)
    lines += design_targets.markdown_section(tables)
    for label, (rows, vehicle) in sweeps.items():
        lines += _sweep_section(label, rows, out, vehicle)
    shares = {n: s for n, t in tables.items() if (s := report.regen_share(t))}
    if shares:
        report.plot_regen(shares, out / "regen_share.png")
        lines += ["## Regenerative braking", "", "Share of the wheels' braking energy recovered by regen, per cycle.",
                  "", "![regen share](regen_share.png)", ""]
    (out / "report.md").write_text("\n".join(lines))
    print(f"wrote {out / 'report.md'}: {len(tables)} vehicle(s), {len(sweeps)} sweep(s)")
    return 0


def _default_vehicles(args, targets) -> list[str]:
    """With ``--sweep`` (and no ``--all``): the swept vehicles the study has results for."""
    every = [n for n in vehicle_names() if n in targets]
    if not args.sweep or args.all:
        return every
    swept = {report.sweep_vehicle(d) for d in args.sweep}
    return [n for n in every if n in swept]


def _validation_section(targets, tables, out: Path) -> list[str]:
    rows = report.comparisons(targets, tables)
    lines = ["## Validation against the study", "",
             "| vehicle | within tolerance | outside |", "|---|---|---|"]
    for name, comps in rows.items():
        outside = ", ".join(f"{c.section}.{c.metric} ({c.error})" for c in comps if not c.ok) or "—"
        lines.append(f"| {name} | {sum(c.ok for c in comps)} of {len(comps)} | {outside} |")
    if rows:
        report.plot_validation(rows, out / "validation.png")
        lines += ["", "![validation](validation.png)", ""]
    lines += ["Every value and its reference: `docs/validation.md` (`hil validate`).", ""]
    return lines


def _sweep_section(label: str, rows: list[dict], out: Path, vehicle: str | None = None) -> list[str]:
    if not rows:
        raise HilError(f"--sweep {label}: no successful point to report")
    lines = [f"## Sweep {label}", "", f"{len(rows)} points."]
    if report.plot_pareto(label, rows, out / f"pareto_{label}.png", vehicle):
        lines += ["", f"![Pareto front of {label}](pareto_{label}.png)"]
    varied = [k[len("set."):] for k in rows[0] if k.startswith("set.")]
    for key in varied:
        name = f"trend_{label}_{key.replace('.', '_')}.png"
        if report.plot_trend(label, key, rows, out / name, vehicle):
            lines += ["", f"![{key} trend]({name})"]
    return lines + [""]
