"""The glider vehicle: DRIVER + HVSC + ideal actuator (MCU) + body (VDS).

``table`` is the study's backward wheel-energy table with the power
requirements of MODELS.md §10; ``metrics`` summarises a forward run over CAN.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ecus.driver.follower import CycleFollower
from ecus.hvsc.wheel_torque import WheelTorqueHvsc
from ecus.plant.glider import GliderEcu, launch_power_kw, steady_power_kw, wheel_energy
from ecus.plant.ideal_drive import IdealDriveEcu
from ecus.units import J_PER_WH, M_PER_S_PER_MPH, mph_to_m_per_s
from ecus.vehicles.params import VehicleParams

TABLE_CYCLES = ("udds", "hwfet", "us06")
COMBINED_WEIGHTS = {"udds": 0.55, "hwfet": 0.45}
PER_KM = ("positive_wh_per_km", "braking_wh_per_km", "net_tractive_wh_per_km")
TRACE_MISS_M_PER_S = 2.0 * M_PER_S_PER_MPH


def combine(rows: Mapping[str, Mapping[str, float]], keys) -> dict[str, float]:
    """The study's combined figure: 55 % UDDS + 45 % HWFET, per-km quantities weighted linearly."""
    return {k: sum(w * rows[c][k] for c, w in COMBINED_WEIGHTS.items()) for k in keys}


def trace_errors_m_per_s(history: Mapping[str, np.ndarray]) -> np.ndarray:
    """|v − v_cycle| per sample. VDS's snapshot at tick k is the speed at tick k+1, hence the shift."""
    v = history["VDS.speed_m_per_s"][:-1]
    target = history["DRIVER.cycle_speed_m_per_s"][1:]
    return np.abs(v - target)


def wheel_metrics(history: Mapping[str, np.ndarray]) -> dict[str, float]:
    """Distance and wheel energies of a forward run, from the VDS accumulators."""
    km = history["VDS.distance_m"][-1] / 1000.0
    pos, neg = history["VDS.wheel_pos_j"][-1], history["VDS.wheel_neg_j"][-1]
    return {"distance_km": float(km),
            "net_tractive_wh_per_km": float((pos + neg) / J_PER_WH / km),
            "positive_wh_per_km": float(pos / J_PER_WH / km),
            "braking_wh_per_km": float(neg / J_PER_WH / km)}


class GliderVehicle:
    def __init__(self, params: VehicleParams) -> None:
        if params.ideal_drive is None:
            raise ValueError("missing key ideal_drive (the glider's actuator)")
        self.params = params
        self.name = params.name

    def build_ecus(self, cycle) -> list:
        p = self.params
        r = p.glider.wheel_radius_m
        return [CycleFollower(p.driver, cycle),
                WheelTorqueHvsc(p.brakes, p.glider.mass_kg),
                IdealDriveEcu(p.ideal_drive, r),
                GliderEcu(p.glider, cycle, (("MCU_Status", "MotorTorque", 1.0),))]

    def metrics(self, history: Mapping[str, np.ndarray], cycle) -> tuple[dict, int]:
        errors = trace_errors_m_per_s(history)
        metrics = wheel_metrics(history)
        metrics["max_speed_error_mph"] = float(errors.max() / M_PER_S_PER_MPH)
        metrics["losses_kj"] = {"friction_brake": float(history["VDS.brake_j"][-1] / 1000.0)}
        return metrics, int(np.count_nonzero(errors > TRACE_MISS_M_PER_S))

    def table(self, bench) -> dict:
        g = self.params.glider
        rows = {}
        for name in TABLE_CYCLES:
            c = bench.cycle(name)
            rows[name] = wheel_energy(g, c.time_s, c.speed_m_per_s, c.grade)
        v60 = mph_to_m_per_s(60.0)
        return {
            "udds": rows["udds"], "hwfet": rows["hwfet"], "combined": combine(rows, PER_KM), "us06": rows["us06"],
            "power_requirements": {
                "accel_11s_1500kg_kw": launch_power_kw(g, 11.0, v60, g.mass_kg),
                "accel_8s_1500kg_kw": launch_power_kw(g, 8.0, v60, g.mass_kg),
                "grade_3p5_60mph_gvwr_kw": steady_power_kw(g, v60, 0.035, g.gvwr_kg),
                "grade_6_60mph_gvwr_kw": steady_power_kw(g, v60, 0.06, g.gvwr_kg),
                "cruise_85mph_gvwr_kw": steady_power_kw(g, mph_to_m_per_s(85.0), 0.0, g.gvwr_kg),
            },
        }
