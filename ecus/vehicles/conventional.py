"""A conventional car: DRIVER + HVSC + ECM (engine) + TCM (gearbox, driveline) + VDS (body, brakes)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ecus.driver.follower import CycleFollower
from ecus.hvsc.conventional import ConventionalHvsc, TractionLimit
from ecus.plant import engine as eng
from ecus.plant.fuels import fuel, mpgge, tank_range_km, wtw_ghg_g_per_km
from ecus.plant.gearbox import GearboxEcu
from ecus.plant.glider import GliderEcu, traction_limit_n
from ecus.units import J_PER_WH
from ecus.vehicles.metrics import combine, cycle_rows, cycle_table, final, trace_misses, wheel_metrics
from ecus.vehicles.params import VehicleParams, pedal_brake_n
from ecus.vehicles.performance import engine_wot_wheel_force_n, performance


class ConventionalVehicle:
    ACCEL_DURATION_S = 40.0  # the launch run (s): longer than the electrified cars' 30 s

    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self.name = params.name
        self.fuel = fuel(params.engine.fuel)

    def build_ecus(self, cycle) -> list:
        p = self.params
        e = p.engine
        r = p.glider.wheel_radius_m
        return [CycleFollower(p.driver, cycle),
                ConventionalHvsc(p.brakes, p.glider.mass_kg, p.monitor, self.traction_limit()),
                eng.EngineEcu(e, p.accessory_w),
                GearboxEcu(p.gearbox, r, e.idle_rad_per_s, e.redline_rad_per_s, cycle.name,
                           traction_limit_n(p.glider) * r),
                GliderEcu(p.glider, cycle, (("TCM_Status", "OutputTorque", 1.0),), pedal_brake_n(p))]

    def traction_limit(self) -> TractionLimit | None:
        """The tyres' limit for the HVSC, where the vehicle file states their adhesion."""
        wheel_max_n = traction_limit_n(self.params.glider)
        if not math.isfinite(wheel_max_n):
            return None
        return TractionLimit(self.params.gearbox, wheel_max_n * self.params.glider.wheel_radius_m)

    def metrics(self, history: Mapping[str, np.ndarray], cycle) -> tuple[dict, int]:
        misses, max_error = trace_misses(history)
        m = wheel_metrics(history)
        km = m["distance_km"]
        fuel_j, shaft_j = final(history, "ECM.fuel_j"), final(history, "ECM.shaft_j")
        accessory_j = final(history, "ECM.accessory_j")
        fuel_wh_per_km = fuel_j / J_PER_WH / km
        burnt = fuel_j > 0.0  # no fuel: an engine never started (no HVSC on the bus), or an outside ECM
        idle_s, decel_s = final(history, "ECM.idle_s"), final(history, "ECM.decel_s")
        idle_w = eng.idle_fuel_w(self.params.engine)
        losses_kj = {"engine": (fuel_j - shaft_j - accessory_j) / 1000.0,
                     "driveline": (final(history, "TCM.input_j") - final(history, "TCM.output_j")) / 1000.0,
                     "accessory": accessory_j / 1000.0,
                     "friction_brake": final(history, "VDS.brake_j") / 1000.0}
        net_j = m["net_tractive_wh_per_km"] * km * J_PER_WH
        m.update({
            "fuel_wh_per_km": fuel_wh_per_km,
            "mpgge": mpgge(fuel_wh_per_km),
            "wtw_ghg_g_per_km": wtw_ghg_g_per_km(fuel_wh_per_km, self.fuel),
            "range_km": tank_range_km(fuel_wh_per_km, self.fuel),
            "propel_powertrain_eff_pct": 100.0 * m["positive_wh_per_km"] / fuel_wh_per_km,
            "road_load_powertrain_eff_pct": 100.0 * m["net_tractive_wh_per_km"] / fuel_wh_per_km,
            "avg_engine_eff_pct": 100.0 * shaft_j / fuel_j if burnt else None,
            "idle_s": idle_s, "decel_s": decel_s,
            "idle_fuel_g_per_s": eng.fuel_rate_g_per_s(self.params.engine, idle_w),
            "idle_decel_fuel_wh_per_km": (idle_s + decel_s) * idle_w / J_PER_WH / km,
            "max_speed_error_mph": max_error,
            "losses_kj": losses_kj,
            "energy_balance_error_pct": (100.0 * (fuel_j - 1000.0 * sum(losses_kj.values()) - net_j) / fuel_j
                                         if burnt else None),
        })
        return m, misses

    def plot(self, result, out_path) -> None:
        from ecus.plots import plot_conventional
        plot_conventional(self.params, result, out_path)

    def validation_variants(self) -> dict[str, dict]:
        """Other settings docs/validation.md reports beside this vehicle: the uncalibrated engine."""
        if self.params.engine.calibration == "none":
            return {}
        return {"as published": {"engine.calibration": "none"}}

    def wheel_force_available_n(self, speed_m_per_s: float) -> float:
        """Largest steady wheel force at a speed, over the gears that keep the engine under redline."""
        p = self.params
        return engine_wot_wheel_force_n(p.engine, p.gearbox, p.glider.wheel_radius_m, speed_m_per_s, p.accessory_w)

    def performance(self, bench) -> dict:
        """0–60 mph, top speed and gradeability, all on the engine's WOT force (``performance``)."""
        return performance(bench, self.params.glider, self.wheel_force_available_n, duration_s=self.ACCEL_DURATION_S)

    def table(self, bench) -> dict:
        rows = cycle_rows(lambda name: bench.run(name).metrics)
        combined = combine(rows, ("fuel_wh_per_km", "wtw_ghg_g_per_km", "net_tractive_wh_per_km"))
        combined["mpgge"] = mpgge(combined["fuel_wh_per_km"])
        combined["range_km"] = tank_range_km(combined["fuel_wh_per_km"], self.fuel)
        return {**cycle_table(rows, combined), "performance": self.performance(bench)}
