"""A through-the-road hybrid's HVSC by equivalent consumption minimisation (ECMS), beside §11's modes.

Each 10 ms tick while propelling, among the ways to meet the driver's demand (engine off and the
machine alone; or the engine at one of ``ecms.torques`` torques from its 10 kW floor to WOT, or on
its minimum-BSFC line, with the machine making up the rest, assist or charge, within its limits) the
one of least

    fuel power + s · machine DC power,     s = equivalence + soc_gain · (SOC_low − SOC)

(W; SOC_low is ``parallel.soc_low``: the charge-sustaining floor of a plug-in, so that charge
depletion ends there as with the five modes). The wheel force of each way is priced with the
gearbox's loss model and the reducer's drag, as the plant has them. The equivalence factor is the price of
battery energy in fuel; 3.0 is the costate of the least-fuel solution (``ecus.fuel_bound``), which
gives 2.8-3.1 for pttr-hev and pttr-phev on all three cycles. Braking: engine off at once, regen
first (mode 5). Where no way meets the demand, the five-mode split takes over (mode 3: engine first,
the machine the rest; mode 1 where the engine cannot run).

This is not docs/models.md §11; it is what an optimal-control HVSC makes of the same components, reported
beside the five modes (``--set parallel.strategy=ecms``). The mode on the bus is 1 (engine off),
2 (engine on, machine charging), 3 (engine on, the machine assisting or idle) or 5 (braking).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ecus.hvsc import parallel_modes as pm
from ecus.hvsc.parallel import ParallelHvsc
from ecus.plant import engine as eng
from ecus.plant import motor as mot
from ecus.plant import reducer
from ecus.plant.gearbox import overall_ratio, wheel_torque_nm, wheel_torques_nm


def equivalence(p: pm.EcmsParams, soc: float, soc_target: float) -> float:
    """Fuel W per machine DC W at a SOC (never below zero)."""
    return max(p.equivalence + p.soc_gain * (soc_target - soc), 0.0)


def engine_torques_nm(s: pm.Situation, n: int) -> list[float]:
    """The engine's candidate torques: off, ``n`` from its floor to WOT, and its minimum-BSFC torque."""
    if not pm.engine_feasible(s):
        return [0.0]
    line = min(max(s.bsfc_nm, s.floor_nm), s.engine_wot_nm)
    return [0.0, *np.linspace(s.floor_nm, s.engine_wot_nm, n).tolist(), line]


def cheapest(costs: Sequence[float | None]) -> int | None:
    """Index of the least cost (W) among the feasible candidates (None: infeasible), the first of equals;
    None where no candidate is feasible."""
    best, best_cost = None, 0.0
    for i, cost in enumerate(costs):
        if cost is not None and (best is None or cost < best_cost):
            best, best_cost = i, cost
    return best


class EcmsParallelHvsc(ParallelHvsc):
    """``reducer_drag_nm``: the rear reducer's drag at the machine (docs/models.md §4), which the machine's
    request includes; the engine's wheel force is priced through the gearbox's loss model."""

    def __init__(self, *args: Any, reducer_drag_nm: float = 0.0) -> None:
        super().__init__(*args)
        self.drag_nm = reducer_drag_nm
        self.soc = self.c.soc_low
        self.braking_engine_off_s = 0.0  # engine off as soon as the brake is pressed

    def engine_wheel_n(self, s: pm.Situation, engine_nm: float) -> float:
        """Wheel force of an engine torque in the present gear, after the gearbox's loss."""
        w_in = s.speed_m_per_s / self.r * overall_ratio(self.gearbox, self.gear)
        return wheel_torque_nm(self.gearbox, self.gear, engine_nm, s.engine_rad_per_s, w_in) / self.r

    def machine_nm(self, s: pm.Situation, wheel_n: float) -> float:
        """Machine torque for a wheel force through the reducer (its drag against the power flow; a
        braking force within the drag is left to the road)."""
        return reducer.machine_torque_nm(wheel_n * self.r, self.drag_nm, s.k_m * self.r)

    def price(self, s: pm.Situation, engines_nm: Sequence[float]) -> tuple[list[float | None], list[float]]:
        """``(costs, machines)``: for each candidate engine torque (N·m, 0 = off) the machine torque (N·m)
        that meets the demand beside it and the cost, fuel power + the equivalence × the machine's DC power
        (W; None where the machine cannot). All candidates at once, each tick's speed terms worked out once;
        the same floats as pricing them one by one (``engine_wheel_n``, ``machine_nm``, the plant's scalar
        models; tests/ecus/hvsc/test_ecms_pricing.py)."""
        w_in = s.speed_m_per_s / self.r * overall_ratio(self.gearbox, self.gear)
        on = [e for e in engines_nm if e > 0.0]
        wheel = iter(wheel_torques_nm(self.gearbox, self.gear, on, s.engine_rad_per_s, w_in))
        burnt = iter(eng.fuel_powers_on_w(self.engine, on, s.engine_rad_per_s))
        fuel = [next(burnt) if e > 0.0 else 0.0 for e in engines_nm]
        machines = [self.machine_nm(s, s.demand_n - (next(wheel) / self.r if e > 0.0 else 0.0)) for e in engines_nm]
        dc = mot.dc_powers_w(self.motor, machines, s.speed_m_per_s * self.n_per_nm)
        price = equivalence(self.c.ecms, self.soc, self.c.soc_low)
        lo, hi = -s.motor_regen_nm, s.motor_propel_nm
        costs = [(f + price * (p if m != 0.0 else 0.0)) if lo <= m <= hi else None
                 for f, m, p in zip(fuel, machines, dc)]
        return costs, machines

    def step(self, t_s: float, rx) -> dict:
        soc = rx["BMS_Status"]["SOC"] / 100.0
        if soc > 0.0:  # the BMS has reported (0 is the DBC's start value)
            self.soc = soc
        return super().step(t_s, rx)

    def _propel(self, s: pm.Situation, app_pct: float) -> tuple[int, float, float]:
        if s.demand_n <= 0.0:
            return pm.ELECTRIC, 0.0, 0.0
        engines = engine_torques_nm(s, self.c.ecms.torques)
        costs, machines = self.price(s, engines)
        best = cheapest(costs)
        if best is None:
            mode = pm.ENGINE_FIRST if pm.engine_feasible(s) else pm.ELECTRIC
            return (mode, *pm.split_nm(mode, s))
        engine, machine = engines[best], machines[best]
        mode = pm.ELECTRIC if engine == 0.0 else (pm.BSFC_LOAD if machine < 0.0 else pm.ENGINE_FIRST)
        return mode, engine, machine
