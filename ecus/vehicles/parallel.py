"""A parallel hybrid: DRIVER + HVSC (five modes) + ECM (engine) + MCU (machine) + BMS (battery, DC/DC)
+ TCM (six-speed, and the rear single speed of a through-the-road car) + VDS.

Two layouts (``parallel.coupling``): through the road (PTTR, engine + six-speed on the front axle,
machine + 7.05:1 on the rear) and belted (BAS, the machine on the crankshaft, ``ecus.plant.two_axle``).
The engine has no mechanical accessory load: the 600 W are a DC/DC load on the battery.

Energy balance of a run: fuel + net internal battery energy = Σ ``losses_kj`` (engine, motor,
battery, driveline, friction brake, accessory; ``generator`` 0: there is none) + net tractive
energy. ``E_in`` of the powertrain efficiencies is the fuel plus the internal battery energy drawn
(net, when discharged). ``mode_share_pct``: the time share of each HVSC mode (1-5).

Tables (``ecus.vehicles.hybrid``): CS results charge balanced; a plug-in adds CD runs from the top of
the SOC window to the CS floor (``parallel.soc_low``); the engine may help during CD (high demand,
mode 4, where the car has a high-demand state; pttr-phev has none), its fuel counted in the CD figures; the CD range ends where the SOC reaches the floor or
the HVSC first calls it low (modes 2 and 3 are charge sustaining).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from ecus.driver.follower import CycleFollower
from ecus.hvsc.parallel import FLOOR_MARGIN, ParallelHvsc, launch_speed_rad_per_s
from ecus.hvsc.parallel_ecms import EcmsParallelHvsc
from ecus.hvsc.parallel_modes import BRAKING, ELECTRIC
from ecus.plant import battery as bat
from ecus.plant import engine as eng
from ecus.plant import motor as mot
from ecus.vehicles.params import pedal_brake_n
from ecus.plant.glider import GliderEcu
from ecus.plant.two_axle import BeltedGearboxEcu, BeltMcuEcu, TwoAxleTcm
from ecus.vehicles import charge
from ecus.vehicles.hybrid import BatteryHybrid
from ecus.vehicles.metrics import final, hybrid_metrics, trace_misses, wheel_metrics
from ecus.vehicles.performance import engine_wot_wheel_force_n, hold_power_w, machine_wheel_force_n, performance

MODES = range(ELECTRIC, BRAKING + 1)


def mode_shares_pct(modes: np.ndarray) -> dict[str, float]:
    """Time share (%) of each mode 1-5 over the run's samples."""
    n = max(len(modes), 1)
    return {str(k): 100.0 * float(np.count_nonzero(modes == k)) / n for k in MODES}


class ParallelVehicle(BatteryHybrid):
    # CD ends where the HVSC first latches SOC low (on the BMS's rounded report, a step before the SOC
    # itself may reach the floor) or the SOC reaches it; an engine helping before (mode 4) is counted
    CD_ON_COLUMN = "HVSC.soc_low"
    CD_FUEL_COLUMN = "ECM.fuel_j"

    @property
    def belted(self) -> bool:
        return self.params.parallel.coupling == "engine_belt"

    def build_ecus(self, cycle) -> list:
        p, c = self.params, self.params.parallel
        e, r = p.engine, p.glider.wheel_radius_m
        battery = dataclasses.replace(p.battery, initial_soc=self.soc_start_for(cycle))
        if self.belted:
            mcu = BeltMcuEcu(p.motor, c.belt_ratio)
            tcm = BeltedGearboxEcu(p.gearbox, r, e.idle_rad_per_s, e.redline_rad_per_s, cycle.name, c.belt_ratio)
        else:
            mcu = mot.McuEcu(p.motor, p.reducer.ratio, r, acting_lag_ticks=0)  # MCU → TCM → VDS in one period (DBC phases)
            # the launch device slips with the engine at the speed where WOT makes its floor (at least idle)
            launch = launch_speed_rad_per_s(e, 1000.0 * c.engine_min_power_kw * FLOOR_MARGIN, False)
            tcm = TwoAxleTcm(p.gearbox, p.reducer, p.motor.torque_max_nm, r, launch, e.redline_rad_per_s, cycle.name)
        args = (p.hvsc, c, p.brakes, p.glider.mass_kg, e, p.gearbox, p.motor,
                None if self.belted else p.reducer.ratio, r, p.accessory_w, cycle.name, p.hvsc_monitor())
        hvsc = (EcmsParallelHvsc(*args, reducer_drag_nm=p.reducer.drag_nm(p.motor.torque_max_nm))
                if c.strategy == "ecms" else ParallelHvsc(*args))
        return [CycleFollower(p.driver, cycle), hvsc,
                eng.EngineEcu(e, 0.0), mcu, bat.BmsEcu(battery, p.accessory_w), tcm,
                GliderEcu(p.glider, cycle, (("TCM_Status", "OutputTorque", 1.0),), pedal_brake_n(p))]

    def metrics(self, history: Mapping[str, np.ndarray], cycle) -> tuple[dict, int]:
        misses, max_error = trace_misses(history)
        m = wheel_metrics(history)
        fuel_j, shaft_j = final(history, "ECM.fuel_j"), final(history, "ECM.shaft_j")
        m.update(hybrid_metrics(history, m, fuel_j, shaft_j, {"engine": (fuel_j - shaft_j) / 1000.0, "generator": 0.0},
                                self.fuel))
        on = history["HVSC.engine_on"] > 0.0
        m.update({
            "engine_on_pct": 100.0 * float(np.mean(on)),
            "engine_starts": int(np.count_nonzero(np.diff(on.astype(int)) > 0)),
            "mode_share_pct": mode_shares_pct(history["HVSC.mode"]),
            "max_speed_error_mph": max_error,
        })
        return m, misses

    def plot(self, result, out_path) -> None:
        from ecus.plots import plot_parallel
        plot_parallel(self.params, result, out_path)

    def validation_variants(self) -> dict[str, dict]:
        """Beside §11's revised five modes, the rule before the revision (``demand_assist``: high demand
        above the machine's peak power, no engine-on timer), a through-the-road car's ECMS HVSC
        (``ecus.hvsc.parallel_ecms``); the uncalibrated engine beside a calibrated one (the E85 family
        needs none; B20 has b20_cidi)."""
        variants = {"demand assist": {"parallel.strategy": "demand_assist"}}
        if not self.belted:
            variants["ECMS"] = {"parallel.strategy": "ecms"}
        if self.params.engine.calibration != "none":
            variants["as published"] = {"engine.calibration": "none"}
        return variants

    # --- procedures (ecus.vehicles.hybrid) ---------------------------------------------------

    def cs_soc_guess(self) -> float:
        c = self.params.parallel
        return 0.5 * (c.soc_low + c.soc_high)

    def charge_balanced_run(self, bench, cycle_name: str, n_scan: int = 5):
        """The CS run of a cycle, charge balanced. The SOC latch makes the SOC gained over a run jump
        where a charging episode starts or ends with the cycle, so a bisection over the whole window
        can close in on a jump instead of a root (pttr-hev, UDDS: +0.033 at 0.555, −0.040 at 0.56,
        while 0.54 balances). So the search starts on ``n_scan`` starts across the SOC band: the first
        of them (in SOC order) that does not charge beyond the tolerance is found by bisection over
        them (the charge a run leaves falls as its start rises); balanced, it is the run; else it and
        the start below it bracket the root, refined by ``charge.charge_balanced``. Without such a
        pair in the band (every start charges, or none does), the battery's window."""
        c, b = self.params.parallel, self.params.battery
        run = charge.remembered(self._runner(bench, cycle_name))  # the search may come back to a scan point
        starts = [float(x) for x in np.linspace(c.soc_low, c.soc_high, n_scan)]
        probed: dict[int, object] = {}

        def charges(i: int) -> bool:
            probed[i] = run(starts[i])
            return charge.imbalance(probed[i].metrics) <= -charge.CHARGE_BALANCE_TOLERANCE

        lo, hi = 0, n_scan
        while lo < hi:
            mid = (lo + hi) // 2
            lo, hi = (mid + 1, hi) if charges(mid) else (lo, mid)
        first = probed.get(lo)
        if first is not None and abs(charge.imbalance(first.metrics)) < charge.CHARGE_BALANCE_TOLERANCE:
            return self._balanced(first, len(probed))
        if 0 < lo < n_scan:
            (s_lo, s_hi), (r_lo, r_hi) = starts[lo - 1:lo + 1], (probed[lo - 1], probed[lo])
            h_lo, h_hi = (r.metrics["soc_end"] - r.metrics["soc_start"] for r in (r_lo, r_hi))
            guess = s_lo + h_lo * (s_hi - s_lo) / (h_lo - h_hi) if h_lo > h_hi else 0.5 * (s_lo + s_hi)
        else:
            s_lo, s_hi, guess = b.soc_min, b.soc_max, self.cs_soc_guess()
        result, iterations = charge.charge_balanced(run, s_lo, s_hi, guess)
        best = min([result, *probed.values()], key=lambda r: abs(charge.imbalance(r.metrics)))
        return self._balanced(best, len(probed) + iterations)

    def _balanced(self, result, iterations: int):
        result.metrics["charge_balance_iterations"] = iterations
        self.balanced_soc[result.cycle] = result.metrics["soc_start"]
        return result

    def cd_floor(self) -> float:
        return self.params.parallel.soc_low

    # --- performance --------------------------------------------------------------------------

    def _engine_force_n(self, speed_m_per_s: float) -> float:
        """Largest steady wheel force of the engine at WOT over the gears that keep it under redline
        (no mechanical accessory load: the accessories are on the DC/DC)."""
        p = self.params
        return engine_wot_wheel_force_n(p.engine, p.gearbox, p.glider.wheel_radius_m, speed_m_per_s, 0.0)

    def _machine_force_n(self, speed_m_per_s: float, dc_budget_w: float) -> float:
        """Wheel force of a rear-axle machine within a DC budget (the BAS machine is not counted: it
        shares the engine's path, whose WOT already binds at top speed and on the grade)."""
        p = self.params
        if self.belted:
            return 0.0
        return machine_wheel_force_n(p.motor, p.reducer, p.glider.wheel_radius_m, speed_m_per_s, dc_budget_w)

    def wheel_force_available_n(self, speed_m_per_s: float) -> float:
        """Peak: engine WOT plus the machine on the battery's discharge limit (less the accessory load)."""
        p = self.params
        discharge_w, _ = bat.power_limits_w(p.battery, self.soc_initial)
        return self._engine_force_n(speed_m_per_s) + self._machine_force_n(speed_m_per_s,
                                                                            discharge_w - p.accessory_w)

    def wheel_force_continuous_n(self, speed_m_per_s: float) -> float:
        """20 minutes: engine WOT plus the machine on the usable battery energy spread over the time."""
        p = self.params
        budget_w = hold_power_w(bat.usable_energy_wh(p.battery)) - p.accessory_w
        return self._engine_force_n(speed_m_per_s) + self._machine_force_n(speed_m_per_s, budget_w)

    def performance(self, bench) -> dict:
        """0–60 mph from the file's starting SOC (full pedal: mode 4, or 3 at low SOC)."""
        return performance(bench, self.params.glider, self.wheel_force_available_n, self.wheel_force_continuous_n,
                           run=lambda launch: self._run_from(bench, launch, self.soc_initial))
