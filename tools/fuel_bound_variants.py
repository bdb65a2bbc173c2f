"""The least charge-sustaining fuel of a through-the-road car's components (``ecus.fuel_bound``) and of
two families of strategies: the engine off or on its minimum-BSFC line only (``line_only``: the
plug-in's CS, "either operate completely along the BSFC line, or be turned off", 9.3.1, whatever
its SOC rule and timer), each in the schedule's gears or in any gear (``any_gear``: whatever gear rule
an HVSC might impose). Each a charge-sustaining DP to the start SOC; a few seconds to half a minute.

    .venv/bin/python tools/fuel_bound_variants.py pttr-phev [udds hwfet us06]
"""

from __future__ import annotations

import argparse
import json

from ecus.fuel_bound import cs_fuel_bound
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.runner import Bench
from hil.vehicles import load_vehicle

VARIANTS = {"any strategy": {}, "any strategy, any gear": {"any_gear": True},
            "line or off": {"line_only": True}, "line or off, any gear": {"line_only": True, "any_gear": True}}
KEYS = ("fuel_wh_per_km", "engine_shaft_wh_per_km", "avg_engine_eff_pct", "net_battery_wh_per_km", "intervals_short")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("name")
    ap.add_argument("cycles", nargs="*", default=["udds", "hwfet", "us06"])
    args = ap.parse_args()
    vehicle = load_vehicle(args.name)
    bench = Bench(vehicle, Network.from_file(DBC_DEFAULT), bus=False)
    for cycle in args.cycles:
        for label, options in VARIANTS.items():
            b = cs_fuel_bound(vehicle.params, bench.cycle(cycle), **options)
            print(json.dumps({"cycle": cycle, "bound": label, **{k: round(b[k], 2) for k in KEYS}}), flush=True)


if __name__ == "__main__":
    main()
