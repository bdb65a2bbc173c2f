"""Fit the engine-family calibrations (E10 SI, B20 CIDI) on their reference cars' fuel figures.

Usage: python docs/calibration/fit_engine.py [FAMILY ...]   (about two minutes per family)

The form (``ecus.plant.engine.EngineCalibration``) is a function of bmep
alone: a part-load friction offset and a full-load enrichment above a
fraction of the bmep at peak torque. The engine's operating points do not
depend on its fuel model (the HVSC sees only torque limits, the driver only
speed), so one uncalibrated direct run per car and cycle records the shaft
torque and speed every 10 ms; each candidate then re-prices that fuel. The
grid is bounded to physically plausible values that keep the family's stated
peak efficiency: fmep offset at zero load −150..+300 kPa (fading to nothing at
the bmep of peak efficiency), enrichment starting at or above the bmep of peak
efficiency (84–96 % of peak-torque bmep, or none), fuel at peak-torque bmep at
most ×1.3 (λ ≈ 0.77). The objective is the sum of squared relative errors of
the reference car's UDDS, HWFET and US06 fuel (targets.yaml); the family's
other sizes are priced too, and a candidate that breaks the study's size
trend (fuel rising with engine size on every cycle) is rejected.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import sys

from ecus.plant.engine import EngineCalibration, bmep_kpa, fuel_power_w
from hil.runtime.runner import Bench
from hil.study.validation import load_targets
from hil.vehicles import load_vehicle

CYCLES = ("udds", "hwfet", "us06")
#: family → (reference car, the family's sizes in increasing engine size)
FAMILIES = {"e10_si": ("conv-100kw", ("conv-84kw", "conv-100kw", "conv-116kw")),
            "b20_cidi": ("diesel-78kw", ("diesel-78kw", "diesel-95kw", "diesel-113kw"))}
GRID = {"fmep_offset_kpa": [-150.0 + 10 * i for i in range(46)],
        "derate_bmep_start": [0.84, 0.86, 0.88, 0.9, 0.92, 0.94, 0.96],
        "derate_at_peak_bmep": [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3]}


def operating_points(vehicle_name: str, decimate: int) -> tuple:
    """The uncalibrated engine's points ``(torque incl. accessory, speed, near zero)`` and km per cycle."""
    vehicle = load_vehicle(vehicle_name, {"engine.calibration": "none"})
    bench = Bench(vehicle, bus=False)
    accessory_w = vehicle.params.accessory_w
    points = {}
    for cycle in CYCLES:
        h = bench.run(cycle).history
        torque, speed = h["ECM.torque_nm"][::decimate], h["ECM.speed_rad_per_s"][::decimate]
        points[cycle] = ([(t + (accessory_w / w if w > 0 else 0.0), w, t <= 0.0) for t, w in zip(torque, speed)
                          if w > 0.0], h["VDS.distance_m"][-1] / 1000.0)
    return vehicle.params.engine, points


def fuel_wh_per_km(engine, points, cal: EngineCalibration, dt_s: float) -> dict[str, float]:
    return {c: sum(fuel_power_w(engine, t, w, nz, cal) for t, w, nz in pts) * dt_s / 3600.0 / km
            for c, (pts, km) in points.items()}


def trend_holds(fuels: list[dict[str, float]]) -> bool:
    """Fuel rises with engine size on every cycle."""
    return all(a[c] < b[c] for a, b in zip(fuels, fuels[1:]) for c in CYCLES)


def fit(family: str, decimate: int = 20) -> dict:
    reference, sizes = FAMILIES[family]
    target = {c: load_targets()[reference][c]["fuel_wh_per_km"] for c in CYCLES}
    priced = {name: operating_points(name, decimate) for name in sizes}
    dt_s = 0.01 * decimate

    def error(cal: EngineCalibration) -> float:
        fuel = fuel_wh_per_km(*priced[reference], cal, dt_s)
        return sum(((fuel[c] - target[c]) / target[c]) ** 2 for c in CYCLES)

    engine = priced[reference][0]
    first = engine.bmep_peak_eff_kpa / bmep_kpa(engine, engine.peak_torque_nm * engine.scale)
    candidates = [EngineCalibration(**dict(zip(GRID, values))) for values in itertools.product(*GRID.values())
                  if values[1] >= first and (values[2] > 0.0 or values[1] == GRID["derate_bmep_start"][-1])]
    ranked = sorted(candidates, key=error)
    best = next(cal for cal in ranked
                if trend_holds([fuel_wh_per_km(*priced[name], cal, dt_s) for name in sizes]))

    def report(cal: EngineCalibration) -> dict:
        return {name: {c: round(v, 1) for c, v in fuel_wh_per_km(*priced[name], cal, dt_s).items()}
                for name in sizes}

    return {"family": family, "reference": reference, "target_fuel_wh_per_km": target,
            "unconstrained_best": dataclasses.asdict(ranked[0]), "calibration": dataclasses.asdict(best),
            "fitted_fuel_wh_per_km": report(best), "uncalibrated_fuel_wh_per_km": report(EngineCalibration())}


def main() -> None:
    for family in sys.argv[1:] or FAMILIES:
        print(json.dumps(fit(family)))


if __name__ == "__main__":
    main()
