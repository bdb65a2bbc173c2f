"""``hil validate``: run every shipped vehicle, compare with the study, write docs/validation.md.

Each vehicle's table is saved as ``results/NAME.json`` beside ``--out`` (``docs/results/`` by
default; ``--results DIR`` elsewhere), which ``hil targets --from`` reads back; the design-targets
verdict of every vehicle with a powertrain closes the file.
"""

from __future__ import annotations

import os
import subprocess
import time
from concurrent.futures import as_completed
from pathlib import Path
from typing import Any

import yaml

from hil import __version__
from hil.study import design_targets
from hil.cli.targets import save_table
from hil.network import Network
from hil.paths import DBC_DEFAULT, ROOT, TARGETS
from hil.study.pool import worker_pool
from hil.study.tables import compute_table, vehicle_table
from hil.study.validation import Comparison, compare, load_targets
from hil.vehicles import ProcedureBench, Vehicle, kept_runs, load_vehicle, validation_variants, vehicle_names

RUN_CYCLES = ("udds", "hwfet", "us06")
SUMMARY = (("udds", "fuel_wh_per_km"), ("hwfet", "fuel_wh_per_km"), ("us06", "fuel_wh_per_km"),
           ("combined", "fuel_wh_per_km"), ("combined", "battery_dc_wh_per_km"), ("combined", "wtw_ghg_g_per_km"),
           ("performance", "zero_to_60_s"),
           ("performance", "top_speed_kph"), ("performance", "gradeability_pct"))


def add_subparser(sub) -> None:
    p = sub.add_parser("validate", help="compare every vehicle with the study; write docs/validation.md")
    p.add_argument("vehicles", nargs="*", metavar="NAME", help="only these vehicles (default: all shipped)")
    p.add_argument("--out", default=str(ROOT / "docs" / "validation.md"), metavar="FILE",
                   help="the validation document to write (default docs/validation.md)")
    p.add_argument("--results", metavar="DIR",
                   help="where each vehicle's table goes as NAME.json (default: results/ beside --out)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="vehicles evaluated in parallel")
    p.add_argument("--strict", action="store_true", help="exit 1 if any value is outside its tolerance")
    p.set_defaults(func=_do_validate)


def forward_runs(vehicle: Vehicle, bench: ProcedureBench) -> dict[str, Any]:
    """The run of each of ``RUN_CYCLES`` after the table: a hybrid's charge-balanced run that its table
    kept (``cs_runs``; run again from the start SOC it reports, 10 ms into the run, it gives the same
    figures but the SOC's, so it is not run again), else the bench's run of the cycle (a conventional
    car's table has run it already: the bench keeps it)."""
    kept = kept_runs(vehicle)
    return {cycle: kept[cycle] if cycle in kept else bench.run(cycle) for cycle in RUN_CYCLES}


def evaluate(name: str, overrides: dict[str, Any] | None = None, bench_type=None) -> dict[str, Any]:
    """The table of a vehicle and a summary of its forward runs (picklable, for worker processes);
    ``bench_type`` as for :func:`hil.study.tables.vehicle_table`."""
    vehicle = load_vehicle(name, overrides)
    done = vehicle_table(vehicle, Network.from_file(DBC_DEFAULT), bench_type=bench_type)
    runs = {}
    for cycle, r in forward_runs(vehicle, done.bench).items():
        runs[cycle] = {"trace_misses": r.trace_misses, **{k: r.metrics.get(k) for k in (
            "max_speed_error_mph", "net_tractive_wh_per_km", "energy_balance_error_pct")}}
    return {"table": done.table, "runs": runs, "variants": validation_variants(vehicle)}


def variant_table(name: str, overrides: dict[str, Any], bench_type=None) -> dict[str, Any]:
    """A variant's table, on the direct path (which tests/hil/runtime/test_direct.py holds to the bus)."""
    return compute_table(name, overrides, bus=False, bench_type=bench_type)


def _sources() -> str:
    """Git tree ids of the code that produced the figures (``hil/``, ``ecus/``, ``dbc/``), if in a checkout."""
    try:
        done = subprocess.run(["git", "rev-parse", "HEAD:hil", "HEAD:ecus", "HEAD:dbc"], cwd=ROOT,
                              capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return ""
    if done.returncode != 0:
        return ""
    hil_tree, ecus_tree, dbc_tree = (line[:12] for line in done.stdout.split())
    return f" Sources: git trees hil {hil_tree}, ecus {ecus_tree}, dbc {dbc_tree}."


def _fmt(x: float | None) -> str:
    return "—" if x is None else f"{x:.4g}"


def _comparison_lines(rows: list[Comparison], variants: list[tuple[str, list[Comparison]]]) -> list[str]:
    """One row per reference value: the study, each variant (value, error), then ours."""
    head = "| section | metric | study | " + "".join(f"{label} | error | " for label, _ in variants)
    head += "ours | error | tolerance | |"
    lines = [head, "|---" * (7 + 2 * len(variants)) + "|"]
    for i, r in enumerate(rows):
        cells = [r.section, r.metric, f"{r.study:g}"]
        for _, comparisons in variants:
            cells += [_fmt(comparisons[i].ours), comparisons[i].error]
        cells += [_fmt(r.ours), r.error, r.rule, "ok" if r.ok else "**out**"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _balance_lines(table: dict) -> list[str]:
    """The charge balance of every charge-sustaining run in a table (docs/models.md §9: |net battery| < 1 %
    of the fuel energy), flagged where the iteration did not get there."""
    cells = []
    for prefix, sections in (("", table), ("cs.", table.get("cs", {}))):
        for cycle, m in sections.items():
            if isinstance(m, dict) and m.get("charge_balance_pct") is not None:
                pct, runs = m["charge_balance_pct"], m.get("charge_balance_iterations")
                count = f" ({runs} run{'s' if runs != 1 else ''})" if runs else ""
                cells.append(f"{prefix}{cycle} {pct:+.2f} %{count}" + ("" if abs(pct) < 1.0 else " **not balanced**"))
    return ["Charge balance (net battery over fuel energy): " + ", ".join(cells) + ".", ""] if cells else []


#: how closely the backward least-fuel model and the forward runs agree: the bound follows the cycle
#: exactly, the bench's driver smooths it (pttr-phev's ECMS run, UDDS, 404.6 Wh/km, comes 1.5 % below
#: the bound to its own end SOC, 410.8; docs/validation_notes.md)
BOUND_AGREEMENT = 0.03


def _over(x: float | None, least: float) -> str:
    return "—" if x is None else f"{100 * (x / least - 1):+.1f} %"


def _bound_lines(table: dict, target: dict, variants: dict[str, dict] | None = None) -> list[str]:
    """The least charge-sustaining fuel of the car's components (``fuel_bound``) beside our CS fuel, each
    variant's (over its own bound: a variant may change the components) and the study's; a study figure
    more than the models' agreement below it is flagged."""
    bound = table.get("fuel_bound")
    if not bound:
        return []
    columns = [("ours", table), *(variants or {}).items()]
    study = target.get("cs", target)
    head = "| cycle | least fuel (Wh/km) | its engine shaft energy (Wh/km) | "
    head += "".join(f"{label} | over least | " for label, _ in columns) + "study | over least | |"
    lines = ["Least charge-sustaining fuel any strategy could reach with these components (`ecus/fuel_bound`: "
             "dynamic programming over the SOC on the exact cycle in 1 s intervals, the 10 kW floor kept), to "
             "the SOC change of the column's charge-balanced run (up to 1 % of its fuel energy in battery "
             "energy, about 3 % of fuel at the bound's costate, so the two carry the same). A forward run may "
             f"come up to about {100 * BOUND_AGREEMENT:g} % below it (its driver smooths the trace within the "
             f"2 mph); a study figure more than {100 * BOUND_AGREEMENT:g} % below is flagged:", "",
             head, "|---" * (6 + 2 * len(columns)) + "|"]
    for cycle, b in bound.items():
        least = b["fuel_wh_per_km"]
        cells = [cycle, f"{least:.1f}", _fmt(b.get("engine_shaft_wh_per_km"))]
        for _, t in columns:  # each against the bound of its own components (a variant may change them)
            mine = t.get("cs", t).get(cycle, {}).get("fuel_wh_per_km")
            own = t.get("fuel_bound", bound).get(cycle, b)["fuel_wh_per_km"]
            cells += [_fmt(mine), _over(mine, own)]
        ref = study.get(cycle, {}).get("fuel_wh_per_km")
        flag = "**study below the least fuel**" if ref is not None and ref < least * (1 - BOUND_AGREEMENT) else ""
        cells += [_fmt(ref), _over(ref, least), flag]
        lines.append("| " + " | ".join(cells) + " |")
    return lines + [""]


def _runs_lines(runs: dict) -> list[str]:
    lines = ["| cycle | trace misses | max speed error (mph) | net tractive, run (Wh/km) | "
             "energy balance error | ", "|---|---|---|---|---|"]
    for cycle, r in runs.items():
        balance = r["energy_balance_error_pct"]
        lines.append(f"| {cycle} | {r['trace_misses']} | {r['max_speed_error_mph']:.2f} | "
                     f"{r['net_tractive_wh_per_km']:.2f} | {'—' if balance is None else f'{balance:+.3f} %'} |")
    return lines


def _size_lines(results: dict[str, dict]) -> list[str]:
    """Fuel against engine size per family (docs/size_trend.yaml): ours per cycle, the change from the
    smallest to the largest engine, the study's, and whether fuel rises with size."""
    path = ROOT / "docs" / "size_trend.yaml"
    if not path.is_file():
        return []
    lines = []
    for family in yaml.safe_load(path.read_text()).values():
        sizes = [n for n in family["sizes"] if n in results]
        if len(sizes) < 2:
            continue
        lines += [f"**{family['title']}** (study: {family['source']})", "",
                  "| cycle | " + " | ".join(sizes) + " | ours, smallest → largest | study | rises with size |",
                  "|---" * (len(sizes) + 4) + "|"]
        for cycle in ("udds", "hwfet", "us06", "combined"):
            fuel = [results[n]["table"].get(cycle, {}).get("fuel_wh_per_km") for n in sizes]
            if any(f is None for f in fuel):
                continue
            study = family.get("study_change_pct", {}).get(cycle)
            rises = all(a < b for a, b in zip(fuel, fuel[1:]))
            lines.append(f"| {cycle} | " + " | ".join(_fmt(f) for f in fuel)
                         + f" | {100 * (fuel[-1] - fuel[0]) / fuel[0]:+.1f} % | "
                         + (f"{study:+.1f} %" if study is not None else "—") + f" | {'yes' if rises else '**no**'} |")
        lines.append("")
    if not lines:
        return []
    return ["## Engine size", "",
            "Fuel (Wh/km) of each family's sizes, calibrated as shipped; the change from the smallest to the "
            "largest engine beside the study's. The study's sensitivity is beyond any Willans engine "
            "(docs/models.md §3 rev.): the direction is reproduced, the size is reported.", ""] + lines


def _summary_lines(results: dict[str, dict]) -> list[str]:
    head = "| vehicle | " + " | ".join(f"{s} {m}" for s, m in SUMMARY) + " |"
    lines = [head, "|---" * (len(SUMMARY) + 1) + "|"]
    for name, res in results.items():
        cells = [_fmt(res["table"].get(s, {}).get(m)) for s, m in SUMMARY]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def _cost(name: str, overrides: dict[str, Any] | None = None) -> int:
    """A rough rank of a job's run time (plug-ins run CD sequences, hybrids iterate the charge balance,
    an ECMS HVSC prices many candidates a tick), so the longest start first and the pool packs well."""
    p = load_vehicle(name, overrides).params
    rank = 1 + (p.battery is not None and p.engine is not None) + 2 * p.plug_in
    return rank * (3 if "ecms" in str((overrides or {}).values()) else 1)


def validate_jobs(names: list[str], targets: dict) -> list[tuple[tuple[str, str, str], Any, tuple]]:
    """``(key, fn, args)`` of every job of ``hil validate``, longest first: each vehicle's table
    (``("table", NAME, "")``: :func:`evaluate`) and each validation variant of a vehicle with targets
    (``("variant", NAME, LABEL)``: :func:`variant_table`)."""
    work = [(("table", n, ""), evaluate, (n,)) for n in names]
    work += [(("variant", n, label), variant_table, (n, ov)) for n in names if n in targets
             for label, ov in validation_variants(load_vehicle(n)).items()]
    work.sort(key=lambda w: -_cost(*w[2]))
    return work


def _run_all(names: list[str], targets: dict, jobs: int) -> tuple[dict, dict]:
    """Every vehicle's table and every validation variant's, all submitted at once, longest first; each
    job's wall time is printed as it ends."""
    work = validate_jobs(names, targets)
    done: dict[tuple, Any] = {}
    with worker_pool(jobs) as pool:
        futures = {pool.submit(_timed, fn, *a): key for key, fn, a in work}
        for future in as_completed(futures):
            key = futures[future]
            done[key], seconds = future.result()
            print(f"{key[1]}{' (' + key[2] + ')' if key[2] else ''}: {seconds:.0f} s", flush=True)
    results = {n: done[("table", n, "")] for n in names}
    variant_tables = {(n, label): v for (kind, n, label), v in done.items() if kind == "variant"}
    return results, variant_tables


def _timed(fn, *args):
    start = time.perf_counter()
    return fn(*args), time.perf_counter() - start


def _do_validate(args) -> int:
    targets = load_targets()
    names = args.vehicles or vehicle_names()
    for name in names:
        load_vehicle(name)  # bad names fail here, before any work
    results, variant_tables = _run_all(names, targets, max(1, args.jobs))
    out = ["# Validation against the study", "",
           f"Generated by `hil validate` (powertrain-hil {__version__}) from `{TARGETS.relative_to(ROOT)}`; "
           "do not edit by hand. Every figure of ours is a lockstep run over CAN (`hil table NAME --json`); "
           "the variant columns run on the direct path (`hil table NAME --no-bus --set ...`)."
           + _sources(), "",
           "## All shipped vehicles", ""] + _summary_lines(results) + [""] + _size_lines(results)
    failures = 0
    for name in names:
        if name not in targets:
            continue
        res = results[name]
        rows = compare(targets[name], res["table"])
        variants = [(label, compare(targets[name], variant_tables[(name, label)])) for label in res["variants"]]
        failures += sum(not r.ok for r in rows)
        out += [f"## {name}", "", f"{sum(r.ok for r in rows)} of {len(rows)} values within tolerance.", ""]
        out += _comparison_lines(rows, variants) + [""] + _balance_lines(res["table"])
        out += _bound_lines(res["table"], targets[name], {label: variant_tables[(name, label)] for label in res["variants"]})
        out += ["Forward runs over CAN:", ""]
        out += _runs_lines(res["runs"]) + [""]
    missing = [n for n in targets if n not in vehicle_names()]
    if missing and not args.vehicles:
        out += ["## Not yet on the bench", "", ", ".join(f"`{n}`" for n in missing), ""]
    notes = ROOT / "docs" / "validation_notes.md"
    if notes.is_file() and not args.vehicles:
        out += [notes.read_text()]
    out += design_targets.markdown_section({n: r["table"] for n, r in results.items()})
    saved = Path(args.results) if args.results else Path(args.out).parent / "results"
    for name, res in results.items():
        save_table(saved, name, res["table"])
    Path(args.out).write_text("\n".join(out))
    print(f"wrote {args.out}: {len(names)} vehicle(s), {failures} value(s) outside tolerance; tables in {saved}/")
    return 1 if (args.strict and failures) else 0
