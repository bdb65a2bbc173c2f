"""A battery-electric car: DRIVER + HVSC + MCU (motor) + BMS (battery, DC/DC) + TCM (single speed) + VDS.

Results (docs/models.md §9): ``battery_dc_wh_per_km`` is the battery's internal
(V_oc·I) energy drawn per km, ``net_battery_wh_per_km`` the same ΔE_internal
(+ = discharged; equal for a car with no other source), ``grid_ac_wh_per_km``
that energy through the charger (87 %), ``range_km`` the usable energy of the
SOC window over the DC consumption, the powertrain efficiencies wheel energy
over internal battery energy. Energy balance: internal battery energy = Σ
``losses_kj`` + net tractive energy.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ecus.driver.follower import CycleFollower
from ecus.hvsc.electric import ElectricHvsc
from ecus.plant import battery as bat
from ecus.plant import motor as mot
from ecus.plant.fuels import ENERGIES, wtw_ghg_g_per_km
from ecus.plant.glider import GliderEcu
from ecus.plant.reducer import ReducerEcu
from ecus.units import J_PER_WH
from ecus.vehicles.metrics import (combine, cycle_rows, cycle_table, electric_side, final, trace_misses,
                                  wheel_metrics)
from ecus.vehicles.params import VehicleParams, pedal_brake_n
from ecus.vehicles.performance import hold_power_w, machine_wheel_force_n, performance

COMBINED_KEYS = ("battery_dc_wh_per_km", "net_battery_wh_per_km", "grid_ac_wh_per_km", "wtw_ghg_g_per_km",
                 "net_tractive_wh_per_km", "regen_recovered_wh_per_km")


class ElectricVehicle:
    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self.name = params.name

    def build_ecus(self, cycle) -> list:
        p = self.params
        r, ratio = p.glider.wheel_radius_m, p.reducer.ratio
        return [CycleFollower(p.driver, cycle),
                ElectricHvsc(p.hvsc, p.brakes, p.glider.mass_kg, p.motor, ratio, r, p.accessory_w, p.hvsc_monitor()),
                mot.McuEcu(p.motor, ratio, r, acting_lag_ticks=0),  # MCU → TCM → VDS in one period (DBC phases)
                bat.BmsEcu(p.battery, p.accessory_w),
                ReducerEcu(p.reducer, p.motor.torque_max_nm, r),
                GliderEcu(p.glider, cycle, (("TCM_Status", "OutputTorque", 1.0),), pedal_brake_n(p))]

    def metrics(self, history: Mapping[str, np.ndarray], cycle) -> tuple[dict, int]:
        misses, max_error = trace_misses(history)
        m = wheel_metrics(history)
        km = m["distance_km"]
        internal_j = final(history, "BMS.internal_j")
        side, losses_kj = electric_side(history, km)
        net_j = m["net_tractive_wh_per_km"] * km * J_PER_WH
        dc = side["battery_dc_wh_per_km"]
        ac = dc / self.params.charger_eff
        mech_pos, mech_neg = final(history, "MCU.mech_pos_j"), final(history, "MCU.mech_neg_j")
        dc_pos, dc_neg = final(history, "MCU.dc_pos_j"), final(history, "MCU.dc_neg_j")
        m.update({
            **side,
            "battery_terminal_wh_per_km": final(history, "BMS.terminal_j") / J_PER_WH / km,
            "grid_ac_wh_per_km": ac,
            "wtw_ghg_g_per_km": wtw_ghg_g_per_km(ac, ENERGIES["grid"]),
            "range_km": bat.usable_energy_wh(self.params.battery) / dc if dc > 0.0 else None,
            "propel_powertrain_eff_pct": 100.0 * m["positive_wh_per_km"] / dc if dc > 0.0 else None,
            "road_load_powertrain_eff_pct": 100.0 * m["net_tractive_wh_per_km"] / dc if dc > 0.0 else None,
            "regen_recovered_wh_per_km": -dc_neg / J_PER_WH / km,
            "avg_motor_propel_eff_pct": 100.0 * mech_pos / dc_pos if dc_pos > 0.0 else None,
            "avg_motor_regen_eff_pct": 100.0 * dc_neg / mech_neg if mech_neg < 0.0 else None,
            "max_speed_error_mph": max_error,
            "losses_kj": losses_kj,
            "energy_balance_error_pct": (100.0 * (internal_j - 1000.0 * sum(losses_kj.values()) - net_j)
                                         / abs(internal_j) if internal_j else None),
        })
        return m, misses

    def plot(self, result, out_path) -> None:
        from ecus.plots import plot_electric
        plot_electric(self.params, result, out_path)

    def validation_variants(self) -> dict[str, dict]:
        """No calibration: the motor and battery equations are used as published (docs/models.md §5, §6)."""
        return {}

    def _wheel_force_n(self, speed_m_per_s: float, power_w: float) -> float:
        """Steady wheel force at a speed with the motor's envelope, ``power_w`` of shaft power at most,
        and the battery's discharge limit (less the accessory load) on its DC power."""
        p = self.params
        discharge_w, _ = bat.power_limits_w(p.battery, p.battery.soc_max)
        return machine_wheel_force_n(p.motor, p.reducer, p.glider.wheel_radius_m, speed_m_per_s,
                                     discharge_w - p.accessory_w, power_w)

    def wheel_force_available_n(self, speed_m_per_s: float) -> float:
        """Largest steady wheel force at a speed (peak machine curve, battery limit)."""
        return self._wheel_force_n(speed_m_per_s, self.params.motor.power_max_kw * 1000.0)

    def wheel_force_continuous_n(self, speed_m_per_s: float) -> float:
        """Wheel force held for 20 minutes: the continuous rating (the peak curve if none), and no more
        DC power than the usable battery energy can give for that time."""
        p = self.params
        mech_w = 1000.0 * (p.motor.continuous_power_kw or p.motor.power_max_kw)
        omega = speed_m_per_s / p.glider.wheel_radius_m * p.reducer.ratio
        budget_w = hold_power_w(bat.usable_energy_wh(p.battery)) - p.accessory_w
        t_energy = mot.propel_torque_for_dc_nm(p.motor, omega, budget_w)
        return self._wheel_force_n(speed_m_per_s, min(mech_w, t_energy * omega))

    def performance(self, bench) -> dict:
        """0–60 mph from the file's SOC; top speed on the peak force, gradeability on the 20-minute one."""
        return performance(bench, self.params.glider, self.wheel_force_available_n, self.wheel_force_continuous_n)

    def table(self, bench) -> dict:
        rows = cycle_rows(lambda name: bench.run(name).metrics)
        combined = combine(rows, COMBINED_KEYS)
        dc = combined["battery_dc_wh_per_km"]
        combined["range_km"] = bat.usable_energy_wh(self.params.battery) / dc
        combined["road_load_powertrain_eff_pct"] = 100.0 * combined["net_tractive_wh_per_km"] / dc
        return {**cycle_table(rows, combined), "performance": self.performance(bench)}
