"""Fit the E10 SI engine-family calibration on the study's conv-100kw fuel figures.

Usage: python docs/calibration/fit_engine.py   (about a minute)

The engine's operating points do not depend on its fuel model (the HVSC sees
only torque limits, the driver only speed), so one uncalibrated bench run per
cycle gives the shaft torque and speed at every 10 ms tick; each candidate
calibration then re-prices that fuel. The grid is bounded to physically
plausible values: fmep slope -40..+20 kPa per 1000 rpm, derating start 30-90 %
of WOT, fuel at WOT at most ×1.3 (λ ≈ 0.77). The best candidate minimises the
sum of squared relative errors over UDDS, HWFET and US06 fuel (targets.yaml).
"""

from __future__ import annotations

import dataclasses
import itertools
import json

from ecus.plant.engine import EngineCalibration, fuel_power_w
from hil.runner import Bench
from hil.validation import load_targets
from hil.vehicles import load_vehicle

VEHICLE = "conv-100kw"
CYCLES = ("udds", "hwfet", "us06")
GRID = {"fmep_c1_kpa_per_krpm": [-40.0 + 5 * i for i in range(13)],
        "derate_load_start": [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9],
        "derate_at_wot": [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3]}


def operating_points(decimate: int) -> dict:
    vehicle = load_vehicle(VEHICLE, {"engine.calibration": "none"})
    bench = Bench(vehicle)
    accessory_w = vehicle.params.accessory_w
    points = {}
    for cycle in CYCLES:
        h = bench.run(cycle).history
        torque, speed = h["ECM.torque_nm"][::decimate], h["ECM.speed_rad_per_s"][::decimate]
        points[cycle] = ([(t + (accessory_w / w if w > 0 else 0.0), w, t <= 0.0) for t, w in zip(torque, speed)],
                         h["VDS.distance_m"][-1] / 1000.0)
    return vehicle.params.engine, points


def fuel_wh_per_km(engine, points, cal: EngineCalibration, dt_s: float) -> dict[str, float]:
    return {c: sum(fuel_power_w(engine, t, w, nz, cal) for t, w, nz in pts) * dt_s / 3600.0 / km
            for c, (pts, km) in points.items()}


def main() -> None:
    target = {c: load_targets()[VEHICLE][c]["fuel_wh_per_km"] for c in CYCLES}
    engine, coarse = operating_points(decimate=10)

    def error(cal: EngineCalibration, points, dt_s: float) -> float:
        fuel = fuel_wh_per_km(engine, points, cal, dt_s)
        return sum(((fuel[c] - target[c]) / target[c]) ** 2 for c in CYCLES)

    candidates = [EngineCalibration(**dict(zip(GRID, values))) for values in itertools.product(*GRID.values())]
    best = min(candidates, key=lambda cal: error(cal, coarse, 0.1))
    _, fine = operating_points(decimate=1)
    fuel = fuel_wh_per_km(engine, fine, best, 0.01)
    print(json.dumps({"calibration": dataclasses.asdict(best), "target_fuel_wh_per_km": target,
                      "fitted_fuel_wh_per_km": {c: round(v, 1) for c, v in fuel.items()}}))


if __name__ == "__main__":
    main()
