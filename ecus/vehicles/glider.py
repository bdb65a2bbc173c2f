"""The glider vehicle: DRIVER + HVSC + ideal actuator (MCU) + body (VDS).

``table`` is the study's backward wheel-energy table with the power
requirements of docs/models.md §10; ``metrics`` summarises a forward run over CAN.
"""

from __future__ import annotations

from collections.abc import Mapping

from ecus.driver.follower import CycleFollower
from ecus.hvsc.wheel_torque import WheelTorqueHvsc
from ecus.plant.glider import GliderEcu, launch_power_kw, steady_power_kw, wheel_energy
from ecus.plant.ideal_drive import IdealDriveEcu
from ecus.units import mph_to_m_per_s
from ecus.vehicles.metrics import combine, cycle_rows, cycle_table, final, trace_misses, wheel_metrics
from ecus.vehicles.params import VehicleParams, pedal_brake_n

PER_KM = ("positive_wh_per_km", "braking_wh_per_km", "net_tractive_wh_per_km")


class GliderVehicle:
    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self.name = params.name

    def build_ecus(self, cycle) -> list:
        p = self.params
        r = p.glider.wheel_radius_m
        return [CycleFollower(p.driver, cycle),
                WheelTorqueHvsc(p.brakes, p.glider.mass_kg),
                IdealDriveEcu(p.ideal_drive, r),
                GliderEcu(p.glider, cycle, (("MCU_Status", "MotorTorque", 1.0),), pedal_brake_n(p))]

    def metrics(self, history: Mapping[str, np.ndarray], cycle) -> tuple[dict, int]:
        misses, max_error = trace_misses(history)
        metrics = wheel_metrics(history)
        metrics["max_speed_error_mph"] = max_error
        metrics["losses_kj"] = {"friction_brake": final(history, "VDS.brake_j") / 1000.0}
        return metrics, misses

    def plot(self, result, out_path) -> None:
        from ecus.plots import plot_glider
        plot_glider(result, out_path)

    def _wheel_energy(self, c) -> dict[str, float]:
        """The backward wheel-energy row of a cycle (``ecus.plant.glider.wheel_energy``)."""
        return wheel_energy(self.params.glider, c.time_s, c.speed_m_per_s, c.grade)

    def table(self, bench) -> dict:
        g = self.params.glider
        rows = cycle_rows(lambda name: self._wheel_energy(bench.cycle(name)))
        v60 = mph_to_m_per_s(60.0)
        return {
            **cycle_table(rows, combine(rows, PER_KM)),
            "power_requirements": {
                "accel_11s_1500kg_kw": launch_power_kw(g, 11.0, v60, g.mass_kg),
                "accel_8s_1500kg_kw": launch_power_kw(g, 8.0, v60, g.mass_kg),
                "grade_3p5_60mph_gvwr_kw": steady_power_kw(g, v60, 0.035, g.gvwr_kg),
                "grade_6_60mph_gvwr_kw": steady_power_kw(g, v60, 0.06, g.gvwr_kg),
                "cruise_85mph_gvwr_kw": steady_power_kw(g, mph_to_m_per_s(85.0), 0.0, g.gvwr_kg),
            },
        }
