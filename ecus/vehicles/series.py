"""A series hybrid: DRIVER + HVSC (genset strategy) + MCU (traction motor) + GCU (engine + generator)
+ BMS (battery, DC/DC) + TCM (single speed) + VDS.

Energy balance of a run: fuel + net internal battery energy = Σ ``losses_kj``
(engine, generator, motor, battery, driveline, friction brake, accessory) +
net tractive energy. ``E_in`` of the powertrain efficiencies is the fuel
plus the internal battery energy drawn (net, when discharged), never grid
energy (MODELS.md §9).

Results (MODELS.md §9): CS figures are charge balanced (``charge.charge_balanced``:
the starting SOC iterated until |net battery energy| < 1 % of the fuel energy);
a plug-in adds CD runs from the top of the SOC window down to the CS floor
(``charge.charge_depleting``) and the SAE J2841 utility-factor weighting.
``range_km`` is the 10 gal tank counted as 10 gasoline-gallon equivalents
(MODELS.md §9), whatever the fuel.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from ecus.driver.follower import CycleFollower
from ecus.hvsc.series import SeriesHvsc
from ecus.plant import battery as bat
from ecus.plant import motor as mot
from ecus.plant.fuels import ENERGIES, fuel, mpgge, tank_range_km, wtw_ghg_g_per_km
from ecus.plant.genset import GcuEcu, operating_line
from ecus.plant.glider import GliderEcu
from ecus.plant.reducer import ReducerEcu, wheel_torque_nm
from ecus.units import J_PER_WH, KPH_PER_M_PER_S, M_PER_S_PER_MPH, mph_to_m_per_s
from ecus.vehicles import charge
from ecus.vehicles.metrics import TABLE_CYCLES, combine, final, time_to_speed_s, trace_misses, wheel_metrics
from ecus.vehicles.params import VehicleParams
from ecus.vehicles.performance import gradeability_pct, top_speed_m_per_s

ACCEL_TARGET_M_PER_S = 100.0 * M_PER_S_PER_MPH
ACCEL_DURATION_S = 30.0
GRADE_HOLD_S = 20.0 * 60.0
CS_KEYS = ("fuel_wh_per_km", "wtw_ghg_g_per_km", "net_tractive_wh_per_km", "net_battery_wh_per_km")
CD_KEYS = ("battery_dc_wh_per_km", "grid_ac_wh_per_km", "cd_range_km", "fuel_wh_per_km", "wtw_ghg_g_per_km")


class SeriesVehicle:
    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self.name = params.name
        self.fuel = fuel(params.engine.fuel)
        self.soc_initial = params.battery.soc_max if params.battery.initial_soc is None else params.battery.initial_soc
        self.soc_start: float | None = None   # set by the procedures while they run
        self.balanced_soc: dict[str, float] = {}  # cycle → charge-balanced starting SOC (from a table)
        self.cs_runs: dict = {}   # the charge-balanced runs of the last table, by cycle
        self.cd_runs: dict = {}   # the CD sequences of the last table, by cycle

    def soc_start_for(self, cycle) -> float:
        """A procedure's starting SOC, else the charge-balanced one of a cycle a table found, else the file's."""
        if self.soc_start is not None:
            return self.soc_start
        return self.balanced_soc.get(cycle.name, self.soc_initial)

    def build_ecus(self, cycle) -> list:
        p = self.params
        r, ratio = p.glider.wheel_radius_m, p.reducer.ratio
        battery = dataclasses.replace(p.battery, initial_soc=self.soc_start_for(cycle))
        return [CycleFollower(p.driver, cycle),
                SeriesHvsc(p.hvsc, p.brakes, p.glider.mass_kg, p.motor, ratio, r, p.accessory_w, p.engine,
                           p.generator, bat.energy_wh(p.battery)),
                mot.McuEcu(p.motor, ratio, r, acting_lag_ticks=2),  # MCU → TCM → VDS
                GcuEcu(p.engine, p.generator),
                bat.BmsEcu(battery, p.accessory_w, loads=(("MCU_Status", "MotorDcPower"), ("GCU_Power", "GenDcPower"))),
                ReducerEcu(p.reducer, p.motor.torque_max_nm, r),
                GliderEcu(p.glider, cycle, (("TCM_Status", "OutputTorque", 1.0),))]

    def metrics(self, history: Mapping[str, np.ndarray], cycle) -> tuple[dict, int]:
        misses, max_error = trace_misses(history)
        m = wheel_metrics(history)
        km = m["distance_km"]
        fuel_j, shaft_j = final(history, "GCU.fuel_j"), final(history, "GCU.shaft_j")
        internal_j = final(history, "BMS.internal_j")
        losses_kj = {"engine": (fuel_j - shaft_j) / 1000.0,
                     "generator": final(history, "GCU.gen_loss_j") / 1000.0,
                     "motor": final(history, "MCU.loss_j") / 1000.0,
                     "battery": final(history, "BMS.loss_j") / 1000.0,
                     "driveline": (final(history, "TCM.input_j") - final(history, "TCM.output_j")) / 1000.0,
                     "friction_brake": final(history, "VDS.brake_j") / 1000.0,
                     "accessory": final(history, "BMS.accessory_j") / 1000.0}
        net_j = m["net_tractive_wh_per_km"] * km * J_PER_WH
        fuel_wh_per_km = fuel_j / J_PER_WH / km
        net_battery = internal_j / J_PER_WH / km
        e_in = fuel_wh_per_km + max(net_battery, 0.0)
        soc = history["BMS.soc"]
        gen_out_j = -final(history, "GCU.dc_j")
        m.update({
            "fuel_wh_per_km": fuel_wh_per_km,
            "mpgge": mpgge(fuel_wh_per_km) if fuel_j > 0.0 else None,
            "wtw_ghg_g_per_km": wtw_ghg_g_per_km(fuel_wh_per_km, self.fuel),
            "range_km": tank_range_km(fuel_wh_per_km) if fuel_j > 0.0 else None,
            "net_battery_wh_per_km": net_battery,
            "battery_dc_wh_per_km": net_battery,
            "propel_powertrain_eff_pct": 100.0 * m["positive_wh_per_km"] / e_in if e_in > 0.0 else None,
            "road_load_powertrain_eff_pct": 100.0 * m["net_tractive_wh_per_km"] / e_in if e_in > 0.0 else None,
            "avg_engine_eff_pct": 100.0 * shaft_j / fuel_j if fuel_j > 0.0 else None,
            "avg_genset_eff_pct": 100.0 * gen_out_j / fuel_j if fuel_j > 0.0 else None,
            "genset_on_s": final(history, "GCU.on_s"),
            "genset_starts": int(final(history, "GCU.starts")),
            "soc_start": float(soc[0]), "soc_end": float(soc[-1]), "soc_lowest": float(soc.min()),
            "charge_balance_pct": 100.0 * net_battery / fuel_wh_per_km if fuel_j > 0.0 else None,
            "bms_over_limit_wh": final(history, "BMS.over_limit_j") / J_PER_WH,
            "max_speed_error_mph": max_error,
            "losses_kj": losses_kj,
            "energy_balance_error_pct": 100.0 * (fuel_j + internal_j - 1000.0 * sum(losses_kj.values()) - net_j)
                                        / (fuel_j + abs(internal_j)),
        })
        return m, misses

    def plot(self, result, out_path) -> None:
        from ecus.plots import plot_series
        plot_series(self.params, result, out_path)

    def validation_variants(self) -> dict[str, dict]:
        """The uncalibrated engine beside the calibrated one; the other strategy beside this one."""
        out = {}
        if self.params.engine.calibration != "none":
            out["as published"] = {"engine.calibration": "none"}
        other = "load_following" if self.params.hvsc.strategy == "thermostatic" else "thermostatic"
        out[other.replace("_", "-")] = {"hvsc.strategy": other}
        return out

    # --- running from a chosen SOC ------------------------------------------------------------

    def _run_from(self, bench, cycle, soc_start: float):
        self.soc_start = soc_start
        try:
            return bench.run(cycle)  # a Cycle object: the bench does not keep it under the name
        finally:
            self.soc_start = None

    def _runner(self, bench, cycle_name: str):
        cycle = bench.cycle(cycle_name)
        return lambda soc_start: self._run_from(bench, cycle, soc_start)

    def charge_balanced_run(self, bench, cycle_name: str):
        """The CS run of a cycle, charge balanced; its metrics carry the iteration count. The start is
        sought in the battery's window, first guess mid-band: a genset kept on for power may hold the
        SOC above the strategy's band (series-base on the US06)."""
        c, b = self.params.hvsc.genset, self.params.battery
        guess = c.soc_on + 0.5 * (c.soc_off - c.soc_on)
        result, iterations = charge.charge_balanced(self._runner(bench, cycle_name), b.soc_min, b.soc_max, guess)
        result.metrics["charge_balance_iterations"] = iterations
        self.balanced_soc[result.cycle] = result.metrics["soc_start"]
        return result

    def charge_depleting_runs(self, bench, cycle_name: str, extra_repeats: int = 0) -> charge.DepletingRuns:
        b = self.params.battery
        return charge.charge_depleting(self._runner(bench, cycle_name), b.soc_max, self.params.hvsc.genset.soc_on,
                                       extra_repeats=extra_repeats)

    # --- tables -------------------------------------------------------------------------------

    def _force_n(self, speed_m_per_s: float, dc_budget_w: float, mech_w: float) -> float:
        p = self.params
        r, ratio = p.glider.wheel_radius_m, p.reducer.ratio
        omega = speed_m_per_s / r * ratio
        t_dc = mot.torque_limits_for_dc_nm(p.motor, omega, dc_budget_w - p.accessory_w, 0.0)[0]
        torque = min(t_dc, mech_w / omega) if omega > 0.0 else t_dc
        return wheel_torque_nm(torque, p.reducer.loss_torque_fraction * p.motor.torque_max_nm, ratio) / r

    def wheel_force_available_n(self, speed_m_per_s: float) -> float:
        """Peak: the battery's discharge limit plus the genset's top power, the motor's peak curve."""
        p = self.params
        discharge_w, _ = bat.power_limits_w(p.battery, p.hvsc.genset.soc_on)
        line = operating_line(p.engine, p.generator)
        return self._force_n(speed_m_per_s, discharge_w + line.max_power_w, 1000.0 * p.motor.power_max_kw)

    def wheel_force_continuous_n(self, speed_m_per_s: float) -> float:
        """20 minutes: the genset at its continuous rating plus the CS band's energy spread over the time."""
        p = self.params
        c = p.hvsc.genset
        band_w = bat.energy_wh(p.battery) * (c.soc_off - c.soc_on) * J_PER_WH / GRADE_HOLD_S
        line = operating_line(p.engine, p.generator)
        mech_w = 1000.0 * (p.motor.continuous_power_kw or p.motor.power_max_kw)
        return self._force_n(speed_m_per_s, line.max_power_w + band_w, mech_w)

    def performance(self, bench) -> dict:
        """0–60 mph with the genset running from the start: the launch begins at the strategy's lower
        SOC limit, where either strategy starts it (the battery's window reaches below it)."""
        launch = bench.make_cycle("acceleration", [0.0, ACCEL_DURATION_S], [ACCEL_TARGET_M_PER_S] * 2)
        result = self._run_from(bench, launch, self.params.hvsc.genset.soc_on)
        g = self.params.glider
        return {"zero_to_60_s": time_to_speed_s(result.history, mph_to_m_per_s(60.0)),
                "top_speed_kph": KPH_PER_M_PER_S * top_speed_m_per_s(g, self.wheel_force_available_n),
                "gradeability_pct": gradeability_pct(g, self.wheel_force_continuous_n, mph_to_m_per_s(60.0))}

    def _cs_table(self, bench) -> dict:
        self.cs_runs = {name: self.charge_balanced_run(bench, name) for name in TABLE_CYCLES}
        rows = {name: r.metrics for name, r in self.cs_runs.items()}
        combined = combine(rows, CS_KEYS)
        f = combined["fuel_wh_per_km"]
        combined.update({"mpgge": mpgge(f), "range_km": tank_range_km(f),
                         "road_load_powertrain_eff_pct": 100.0 * combined["net_tractive_wh_per_km"] / f})
        return {"udds": rows["udds"], "hwfet": rows["hwfet"], "combined": combined, "us06": rows["us06"]}

    def _cd_table(self, bench) -> dict:
        grid, own = ENERGIES["grid"].wtw_ghg_g_per_kwh, self.fuel.wtw_ghg_g_per_kwh
        self.cd_runs = {name: self.charge_depleting_runs(bench, name) for name in TABLE_CYCLES}
        rows = {name: runs.metrics(self.params.charger_eff, grid, own) for name, runs in self.cd_runs.items()}
        return {"udds": rows["udds"], "hwfet": rows["hwfet"], "combined": combine(rows, CD_KEYS), "us06": rows["us06"]}

    def table(self, bench) -> dict:
        cs = self._cs_table(bench)
        if not self.params.plug_in:
            return {**cs, "performance": self.performance(bench)}
        cd = self._cd_table(bench)
        cs_c, cd_c = cs["combined"], cd["combined"]
        uf = charge.utility_factor(cd_c["cd_range_km"])
        fuel_w = (1.0 - uf) * cs_c["fuel_wh_per_km"] + uf * cd_c["fuel_wh_per_km"]
        grid_w = uf * cd_c["grid_ac_wh_per_km"]
        weighted = {"utility_factor": uf, "fuel_wh_per_km": fuel_w, "grid_ac_wh_per_km": grid_w,
                    "total_wh_per_km": fuel_w + grid_w,
                    "wtw_ghg_g_per_km": (1.0 - uf) * cs_c["wtw_ghg_g_per_km"] + uf * cd_c["wtw_ghg_g_per_km"]}
        return {"cs": cs, "cd": cd, "uf_weighted": weighted, "performance": self.performance(bench)}

    def plot_j1711(self, bench, out_path, cycle_name: str = "udds") -> charge.DepletingRuns:
        """J1711-style figure of a CD + CS sequence (fuel and electricity per repeat, SOC)."""
        from ecus.plots import plot_j1711
        runs = self.charge_depleting_runs(bench, cycle_name, extra_repeats=1)
        plot_j1711(self.params, cycle_name, runs, out_path)
        return runs
