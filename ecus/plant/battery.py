"""The battery (docs/models.md §6) as pure functions, and the BMS ECU.

Internal-resistance model: open-circuit voltage ``V_oc`` (constant) behind
``R_int = r_int_ohm_kwh / E_cap``. Discharge is positive. For a terminal
power demand P::

    I = (V_oc − sqrt(V_oc² − 4·R_int·P)) / (2·R_int)
    V_term = V_oc − I·R_int,  P_loss = I²·R_int,  P_internal = V_oc·I
    SOC ← SOC − P_internal·dt / E_cap

Sizing from mass: a lithium-ion ``energy`` or ``power`` class gives the
specific energy and power of the cells (``CLASSES``); a vehicle may state the
rated figures instead (``energy_kwh``, ``power_kw``).

Limits are enforced through frames: the BMS reports the discharge and charge
power it allows at its terminals (the pack's peak power; zero at the bottom
or top of the SOC window) and the HVSC keeps the machines within them. The
pack itself delivers what the bus draws (a battery cannot refuse current),
up to the real root of the quadratic; power beyond the reported limits (the
HVSC's frame latency) is counted in ``over_limit_j``, not hidden. The DC/DC
accessory load is a constant draw on the terminals, at standstill too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from ecus.frames import Frames, Layout
from ecus.params import check_range
from ecus.units import J_PER_WH


@dataclass(frozen=True)
class BatteryClass:
    specific_energy_wh_per_kg: float
    specific_power_w_per_kg: float


CLASSES = {"energy": BatteryClass(120.0, 400.0), "power": BatteryClass(75.0, 1200.0)}


@dataclass(frozen=True)
class BatteryParams:
    """A pack: cells of a class and mass, rated energy/power (None: sized from the cell mass),
    SOC window, open-circuit voltage and the resistance constant (Ω·kWh)."""

    battery_class: str
    cell_mass_kg: float
    ess_mass_kg: float                 # pack with packaging (≈ 1.15–1.2 × cells); part of the test mass
    soc_max: float
    soc_min: float
    energy_kwh: float | None = None
    power_kw: float | None = None
    initial_soc: float | None = None   # None: the top of the window
    voc_v: float = 350.0
    r_int_ohm_kwh: float = 1.2
    discharge_limit_kw: float | None = None  # BMS calibration below the pack's peak power (None: the peak)
    charge_limit_kw: float | None = None

    def __post_init__(self) -> None:
        if self.battery_class not in CLASSES:
            raise ValueError(f"battery_class: expected one of {', '.join(CLASSES)}, got {self.battery_class!r}")
        for name in ("cell_mass_kg", "voc_v", "r_int_ohm_kwh"):
            check_range(name, getattr(self, name), lo=0.0, lo_open=True)
        check_range("ess_mass_kg", self.ess_mass_kg, lo=self.cell_mass_kg)
        for name in ("energy_kwh", "power_kw"):
            if getattr(self, name) is not None:
                check_range(name, getattr(self, name), lo=0.0, lo_open=True)
        for name in ("discharge_limit_kw", "charge_limit_kw"):
            if getattr(self, name) is not None:
                check_range(name, getattr(self, name), lo=0.0)
        check_range("soc_max", self.soc_max, lo=0.0, hi=1.0, lo_open=True)
        check_range("soc_min", self.soc_min, lo=0.0, hi=self.soc_max)
        if self.soc_min >= self.soc_max:
            raise ValueError(f"soc_min: expected a value < soc_max {self.soc_max:g}, got {self.soc_min:g}")
        if self.initial_soc is not None:
            check_range("initial_soc", self.initial_soc, lo=0.0, hi=1.0)


def sized_from_mass(battery_class: str, cell_mass_kg: float) -> tuple[float, float]:
    """``(energy_wh, power_w)`` of ``cell_mass_kg`` of lithium-ion cells of a class (docs/models.md §6)."""
    c = CLASSES[battery_class]
    return cell_mass_kg * c.specific_energy_wh_per_kg, cell_mass_kg * c.specific_power_w_per_kg


def energy_wh(p: BatteryParams) -> float:
    """Capacity E_cap (Wh): the rating if stated, else from the cell mass."""
    return p.energy_kwh * 1000.0 if p.energy_kwh is not None else sized_from_mass(p.battery_class,
                                                                                   p.cell_mass_kg)[0]


def peak_power_w(p: BatteryParams) -> float:
    return p.power_kw * 1000.0 if p.power_kw is not None else sized_from_mass(p.battery_class,
                                                                               p.cell_mass_kg)[1]


def r_int_ohm(p: BatteryParams) -> float:
    return p.r_int_ohm_kwh / (energy_wh(p) / 1000.0)


def usable_energy_wh(p: BatteryParams) -> float:
    """Energy of the SOC window."""
    return energy_wh(p) * (p.soc_max - p.soc_min)


def max_terminal_power_w(p: BatteryParams) -> float:
    """The real root's bound: the most a pack can deliver at its terminals, V_oc²/(4·R_int)."""
    return p.voc_v * p.voc_v / (4.0 * r_int_ohm(p))


def current_a(voc_v: float, r_ohm: float, terminal_w):
    """Pack current (A, + = discharge) for a terminal power (W); works on arrays.
    The rationalised form of (V_oc − sqrt(V_oc² − 4RP))/(2R), exact at P = 0."""
    root = (voc_v * voc_v - 4.0 * r_ohm * terminal_w) ** 0.5
    return 2.0 * terminal_w / (voc_v + root)


def power_limits_w(p: BatteryParams, soc: float) -> tuple[float, float]:
    """``(discharge, charge)`` terminal power the BMS allows at a SOC: the pack's peak power
    (or the BMS calibration) inside the SOC window, zero at its bottom (discharge) or top (charge)."""
    peak = min(peak_power_w(p), max_terminal_power_w(p))
    discharge = peak if p.discharge_limit_kw is None else min(peak, 1000.0 * p.discharge_limit_kw)
    charge = peak if p.charge_limit_kw is None else min(peak, 1000.0 * p.charge_limit_kw)
    return (discharge if soc > p.soc_min else 0.0), (charge if soc < p.soc_max else 0.0)


@dataclass
class BatteryState:
    soc: float
    current_a: float = 0.0
    voltage_v: float = 0.0
    terminal_w: float = 0.0
    internal_j: float = 0.0      # ∫ V_oc·I dt, + = drawn from the cells
    loss_j: float = 0.0          # ∫ I²·R dt
    terminal_j: float = 0.0      # ∫ P_terminal dt
    over_limit_j: float = 0.0    # ∫ power beyond the limits reported, by the bus's demand
    unserved_j: float = 0.0      # demand beyond the real root or an empty pack (not delivered)


def step(p: BatteryParams, s: BatteryState, terminal_w: float, limits_w: tuple[float, float],
         dt_s: float) -> BatteryState:
    """Deliver ``terminal_w`` (W, + = discharge) for ``dt_s``; ``limits_w`` are the limits reported."""
    r = r_int_ohm(p)
    cap_j = energy_wh(p) * J_PER_WH
    served = min(terminal_w, max_terminal_power_w(p))
    if s.soc <= 0.0 and served > 0.0:
        served = 0.0
    current = current_a(p.voc_v, r, served)
    internal = p.voc_v * current
    discharge, charge = limits_w
    over = max(0.0, terminal_w - discharge, -terminal_w - charge)
    return BatteryState(
        soc=s.soc - internal * dt_s / cap_j,
        current_a=current, voltage_v=p.voc_v - current * r, terminal_w=served,
        internal_j=s.internal_j + internal * dt_s,
        loss_j=s.loss_j + current * current * r * dt_s,
        terminal_j=s.terminal_j + served * dt_s,
        over_limit_j=s.over_limit_j + over * dt_s,
        unserved_j=s.unserved_j + (terminal_w - served) * dt_s)


class BmsEcu:
    """BMS node: the pack, the DC/DC accessory load on its terminals, and the limits it enforces.

    Its load is the sum of the machines' ``MotorDcPower`` (``loads``: (message, signal) pairs, kW)
    plus ``accessory_w``. The pack integrates every 10 ms, each machine frame once; it reports
    ``BMS_Status`` and ``BMS_Limits`` every 100 ms (the DBC's cycle times).
    """

    node = "BMS"
    period_s = 0.01
    tx: ClassVar[Layout] = {"BMS_Status": ("SOC", "PackVoltage", "PackCurrent"),
                            "BMS_Limits": ("DischargePowerLimit", "ChargePowerLimit")}

    def __init__(self, params: BatteryParams, accessory_w: float,
                 loads: tuple[tuple[str, str], ...] = (("MCU_Status", "MotorDcPower"),)) -> None:
        self.p = params
        self.accessory_w = accessory_w
        self.loads = loads
        self.rx: Layout = {}
        for msg, sig in loads:
            self.rx[msg] = (*self.rx.get(msg, ()), sig)
        soc0 = params.soc_max if params.initial_soc is None else params.initial_soc
        self.state = BatteryState(soc=soc0, voltage_v=params.voc_v)
        self.accessory_j = 0.0
        self.limits_w = power_limits_w(params, soc0)
        self._out: Frames = {"BMS_Status": {}, "BMS_Limits": {}}

    def step(self, t_s: float, rx) -> dict:
        demand_w = self.accessory_w
        for msg, sig in self.loads:
            demand_w += 1000.0 * rx[msg][sig]
        s = self.state = step(self.p, self.state, demand_w, self.limits_w, self.period_s)
        self.accessory_j += self.accessory_w * self.period_s
        discharge, charge = self.limits_w = power_limits_w(self.p, s.soc)
        status, limits = self._out["BMS_Status"], self._out["BMS_Limits"]
        status["SOC"] = 100.0 * min(max(s.soc, 0.0), 1.0)
        status["PackVoltage"] = s.voltage_v
        status["PackCurrent"] = s.current_a
        limits["DischargePowerLimit"] = discharge / 1000.0
        limits["ChargePowerLimit"] = charge / 1000.0
        return self._out

    def snapshot(self) -> dict[str, float]:
        s = self.state
        return {"soc": s.soc, "current_a": s.current_a, "voltage_v": s.voltage_v, "terminal_w": s.terminal_w,
                "internal_j": s.internal_j, "loss_j": s.loss_j, "terminal_j": s.terminal_j,
                "accessory_j": self.accessory_j, "over_limit_j": s.over_limit_j, "unserved_j": s.unserved_j,
                "discharge_limit_w": self.limits_w[0], "charge_limit_w": self.limits_w[1]}
