"""A series hybrid: DRIVER + HVSC (genset strategy) + MCU (traction motor) + GCU (engine + generator)
+ BMS (battery, DC/DC) + TCM (single speed) + VDS.

Energy balance of a run: fuel + net internal battery energy = Σ ``losses_kj``
(engine, generator, motor, battery, driveline, friction brake, accessory) +
net tractive energy. ``E_in`` of the powertrain efficiencies is the fuel
plus the internal battery energy drawn (net, when discharged), never grid
energy (docs/models.md §9).

Results (docs/models.md §9): CS figures are charge balanced (``charge.charge_balanced``:
the starting SOC iterated until |net battery energy| < 1 % of the fuel energy);
a plug-in adds CD runs from the top of the SOC window down to the CS floor
(``charge.charge_depleting``) and the SAE J2841 utility-factor weighting.
``range_km`` is the energy of the 10 gal tank of the car's own fuel (docs/models.md §9 rev.).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from ecus.driver.follower import CycleFollower
from ecus.hvsc.series import SeriesHvsc
from ecus.plant import battery as bat
from ecus.plant import motor as mot
from ecus.plant.genset import GcuEcu, operating_line
from ecus.vehicles.params import pedal_brake_n
from ecus.plant.glider import GliderEcu
from ecus.plant.reducer import ReducerEcu
from ecus.vehicles.hybrid import BatteryHybrid
from ecus.vehicles.metrics import final, hybrid_metrics, trace_misses, wheel_metrics
from ecus.vehicles.performance import hold_power_w, machine_wheel_force_n, performance


class SeriesVehicle(BatteryHybrid):
    def build_ecus(self, cycle) -> list:
        p = self.params
        r, ratio = p.glider.wheel_radius_m, p.reducer.ratio
        battery = dataclasses.replace(p.battery, initial_soc=self.soc_start_for(cycle))
        hvsc = p.hvsc   # thermostatic: the cycle's own band if the file gives one (hvsc.genset.bands)
        if hvsc.strategy == "thermostatic":
            hvsc = dataclasses.replace(hvsc, genset=hvsc.genset.for_cycle(cycle.name))
        return [CycleFollower(p.driver, cycle),
                SeriesHvsc(hvsc, p.brakes, p.glider.mass_kg, p.motor, ratio, r, p.accessory_w, p.engine,
                           p.generator, bat.energy_wh(p.battery), p.hvsc_monitor()),
                mot.McuEcu(p.motor, ratio, r, acting_lag_ticks=0),  # MCU → TCM → VDS in one period (DBC phases)
                GcuEcu(p.engine, p.generator),
                bat.BmsEcu(battery, p.accessory_w, loads=(("MCU_Status", "MotorDcPower"), ("GCU_Power", "GenDcPower"))),
                ReducerEcu(p.reducer, p.motor.torque_max_nm, r),
                GliderEcu(p.glider, cycle, (("TCM_Status", "OutputTorque", 1.0),), pedal_brake_n(p))]

    def metrics(self, history: Mapping[str, np.ndarray], cycle) -> tuple[dict, int]:
        misses, max_error = trace_misses(history)
        m = wheel_metrics(history)
        fuel_j, shaft_j = final(history, "GCU.fuel_j"), final(history, "GCU.shaft_j")
        fuel_losses = {"engine": (fuel_j - shaft_j) / 1000.0, "generator": final(history, "GCU.gen_loss_j") / 1000.0}
        m.update(hybrid_metrics(history, m, fuel_j, shaft_j, fuel_losses, self.fuel))
        m.update({
            "avg_genset_eff_pct": -100.0 * final(history, "GCU.dc_j") / fuel_j if fuel_j > 0.0 else None,
            "genset_on_s": final(history, "GCU.on_s"),
            "genset_starts": int(final(history, "GCU.starts")),
            "max_speed_error_mph": max_error,
        })
        return m, misses

    def plot(self, result, out_path) -> None:
        from ecus.plots import plot_series
        plot_series(self.params, result, out_path)

    def validation_variants(self) -> dict[str, dict]:
        """The uncalibrated engine beside the calibrated one; the other strategy beside this one; the
        thermostat's remedies beside the default: a US06 band alone (without the shortfall rule), the
        shortfall rule alone (the strategy's own band), or the rule where the car goes without it."""
        out = {}
        if self.params.engine.calibration != "none":
            out["as published"] = {"engine.calibration": "none"}
        other = "load_following" if self.params.hvsc.strategy == "thermostatic" else "thermostatic"
        out[other.replace("_", "-")] = {"hvsc.strategy": other}
        g = self.params.hvsc.genset
        if self.params.hvsc.strategy == "thermostatic":
            band = g.bands.us06
            if band is not None and band.shortfall_assist:
                out["US06 band alone"] = {"hvsc.genset.bands.us06.shortfall_assist": False}
            if band is not None:
                out["shortfall rule, no band"] = {"hvsc.genset.shortfall_assist": True,
                                                  "hvsc.genset.bands.us06.soc_on": g.soc_on,
                                                  "hvsc.genset.bands.us06.soc_off": g.soc_off}
            elif not g.shortfall_assist:
                out["shortfall rule"] = {"hvsc.genset.shortfall_assist": True}
        return out

    def cs_soc_guess(self) -> float:
        """Mid-band: a genset kept on for power may hold the SOC above the strategy's band (series-base
        on the US06), so the iteration searches the battery's whole window from there."""
        c = self.params.hvsc.genset
        return c.soc_on + 0.5 * (c.soc_off - c.soc_on)

    def cd_floor(self) -> float:
        return self.params.hvsc.genset.soc_on

    # --- tables -------------------------------------------------------------------------------

    def _force_n(self, speed_m_per_s: float, dc_budget_w: float, mech_w: float) -> float:
        """Traction motor's wheel force (N) on ``dc_budget_w`` (W, less the accessory load), ``mech_w`` (W) at most."""
        p = self.params
        return machine_wheel_force_n(p.motor, p.reducer, p.glider.wheel_radius_m, speed_m_per_s,
                                     dc_budget_w - p.accessory_w, mech_w)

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
        band_w = hold_power_w(bat.energy_wh(p.battery) * (c.soc_off - c.soc_on))
        line = operating_line(p.engine, p.generator)
        mech_w = 1000.0 * (p.motor.continuous_power_kw or p.motor.power_max_kw)
        return self._force_n(speed_m_per_s, line.max_power_w + band_w, mech_w)

    def performance(self, bench) -> dict:
        """0–60 mph with the genset running from the start: the launch begins at the strategy's lower
        SOC limit, where either strategy starts it (the battery's window reaches below it)."""
        soc_on = self.params.hvsc.genset.soc_on
        return performance(bench, self.params.glider, self.wheel_force_available_n, self.wheel_force_continuous_n,
                           run=lambda launch: self._run_from(bench, launch, soc_on))
