"""The study's iteration of the PTTR high-demand threshold (3.8: "iterated to first meet the drive
schedule, then most efficiently navigate each drive cycle"): for each value of
``parallel.demand_high_kw.<cycle>`` the charge-balanced CS run of that cycle on the direct path,
its trace misses, charge balance and fuel; the chosen value is the one of least fuel among those
with 0 trace misses.

    .venv/bin/python tools/pttr_threshold_sweep.py pttr-hev udds 10 20 27 40 1000 [--set K=V ...]
"""

from __future__ import annotations

import argparse
import json

from hil.network import Network
from hil.overrides import parse_overrides
from hil.paths import DBC_DEFAULT
from hil.runtime.runner import Bench
from hil.vehicles import load_vehicle


def sweep(name: str, cycle: str, values_kw: list[float], overrides: dict) -> list[dict]:
    """One charge-balanced run of ``cycle`` per threshold value (kW)."""
    rows = []
    for kw in values_kw:
        vehicle = load_vehicle(name, {**overrides, f"parallel.demand_high_kw.{cycle}": kw})
        run = vehicle.charge_balanced_run(Bench(vehicle, Network.from_file(DBC_DEFAULT), bus=False), cycle)
        m = run.metrics
        rows.append({"threshold_kw": kw, "trace_misses": run.trace_misses, "fuel_wh_per_km": m["fuel_wh_per_km"],
                     "charge_balance_pct": m["charge_balance_pct"], "avg_engine_eff_pct": m["avg_engine_eff_pct"],
                     "energy_balance_error_pct": m["energy_balance_error_pct"], "modes": m["mode_share_pct"]})
        print(json.dumps(rows[-1]), flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("name")
    ap.add_argument("cycle", choices=("udds", "hwfet", "us06"))
    ap.add_argument("values", nargs="+", type=float, help="thresholds, kW")
    ap.add_argument("--set", action="append", dest="overrides", metavar="KEY.PATH=VALUE")
    args = ap.parse_args()
    rows = sweep(args.name, args.cycle, args.values, parse_overrides(args.overrides))
    ok = [r for r in rows if r["trace_misses"] == 0]
    best = min(ok, key=lambda r: r["fuel_wh_per_km"]) if ok else None
    print("chosen:", json.dumps(best and {k: best[k] for k in ("threshold_kw", "fuel_wh_per_km")}))


if __name__ == "__main__":
    main()
