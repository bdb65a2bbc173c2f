"""The parallel hybrid's supervisory logic as pure functions (docs/models.md §11): parameters, the
minimum-BSFC line, the mode choice and the torque split of each mode.

Modes (``HVSC_DriveCmd.HvscMode``): by (SOC high/low) × (demand high/low)

====  ===========================  =================================================================
mode  when                         engine / machine
====  ===========================  =================================================================
1     SOC high, demand low         electric only: engine off, the machine meets the demand
2     SOC low, demand low          engine on its minimum-BSFC line, the machine loads it (charges)
                                   or assists so that the sum meets the demand
3     SOC low, demand high         engine first (up to WOT), the machine the rest
4     SOC high, demand high        machine first (to its limit), the engine the rest
5     braking for more than 5 s    engine off, regenerative braking first, friction the rest
====  ===========================  =================================================================

"Demand" is the driver's wheel force: the accelerator pedal × the summed engine (WOT) + machine torque
curves at the wheels now (the study's Figure 3-31, every mode). Strategy ``five_modes`` (the study's
3.8 and 9.2-9.3, docs/models.md §11 rev.): the demand is high above the cycle's wheel-power threshold
(``DemandThresholds``) or where the low-demand mode of the SOC state cannot meet it: SOC low, the
engine on its minimum-BSFC line with the machine assisting to its limit (mode 2); SOC high, the
machine alone (mode 1). ``high_demand: false`` (a machine that meets every demand, pttr-phev): no
threshold, the demand high only where the low-demand mode cannot meet it (never on the drive cycles,
so there the engine is on its line or off; a full-pedal launch still gets both sources). Strategy ``demand_assist`` (the rule before the
revision, a validation variant): high above the machine's peak shaft power or where the machine alone
could not give the wheel force. The engine, when on, never makes less than
``engine_min_power_kw`` (10 kW): where its floor cannot be absorbed (the machine's charging torque
and the battery's charge limit are too small at that speed) or it cannot make that power at its speed
(WOT short of 10 kW), it stays off and the machine drives alone (mode 1). A through-the-road car's
launch device slips with the engine at ``launch_speed_rad_per_s`` (WOT = the floor) at least, so the
engine can help from rest. SOC
"low" latches at or below ``soc_low`` and clears above ``soc_high``.

Forces are at the wheels (N), torques at each machine's shaft (N·m); ``k_e`` and ``k_m`` are the wheel
force per N·m of engine and of machine torque in the present gear.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ecus.interp import Table1D
from ecus.params import check_range
from ecus.plant import engine as eng

COUPLINGS = ("rear_axle", "engine_belt")
STRATEGIES = ("five_modes", "demand_assist", "ecms")
ELECTRIC, BSFC_LOAD, ENGINE_FIRST, MOTOR_FIRST, BRAKING = 1, 2, 3, 4, 5


@dataclass(frozen=True)
class DemandThresholds:
    """The wheel power (kW) above which the demand is high, per cycle (user cycles use ``udds``)."""

    udds: float
    hwfet: float
    us06: float

    def __post_init__(self) -> None:
        for name in ("udds", "hwfet", "us06"):
            check_range(name, getattr(self, name), lo=0.0)

    def for_cycle(self, cycle_name: str) -> float:
        return 1000.0 * getattr(self, cycle_name if cycle_name in ("udds", "hwfet", "us06") else "udds")


@dataclass(frozen=True)
class EcmsParams:
    """Equivalent consumption minimisation (``strategy: ecms``, beyond docs/models.md §11): each tick the
    engine torque (off, or floor to WOT) of least fuel power + ``equivalence`` × the machine's DC power,
    the equivalence rising by ``soc_gain`` per unit of SOC below the band's middle."""

    equivalence: float = 3.0   # fuel W per battery W: the fuel bound's costate (docs/validation_notes.md)
    soc_gain: float = 10.0     # per unit of SOC
    torques: int = 12          # engine torques tried between the floor and WOT

    def __post_init__(self) -> None:
        check_range("equivalence", self.equivalence, lo=0.0, lo_open=True)
        check_range("soc_gain", self.soc_gain, lo=0.0)
        if self.torques < 2:
            raise ValueError(f"torques: expected at least 2, got {self.torques}")


@dataclass(frozen=True)
class ParallelControlParams:
    """The ``parallel`` section of a vehicle file: how the machine is coupled and the mode rules."""

    coupling: str                      # rear_axle (PTTR) or engine_belt (BAS)
    demand_high_kw: DemandThresholds
    soc_low: float                     # SOC low at or below this ...
    soc_high: float                    # ... until above this
    belt_ratio: float = 1.0            # engine_belt: machine turns per engine turn
    engine_min_power_kw: float = 10.0  # the engine never runs below this when on
    braking_engine_off_s: float = 5.0  # mode 5 after braking for longer than this
    engine_min_on_s: float = 0.0       # once started the engine runs at least this long (0: no timer)
    high_demand: bool = True           # five_modes: false = no threshold (modes 3, 4 only where needed)
    #: five_modes: a running engine's demand stays high until this far below the threshold (our choice:
    #: without it a demand at the threshold switched the engine every period on the bus)
    demand_high_hysteresis_kw: float = 1.0
    strategy: str = "five_modes"       # five_modes, demand_assist (docs/models.md §11) or ecms (rear_axle only)
    ecms: EcmsParams = field(default_factory=EcmsParams)

    def __post_init__(self) -> None:
        if self.coupling not in COUPLINGS:
            raise ValueError(f"coupling: expected one of {', '.join(COUPLINGS)}, got {self.coupling!r}")
        if self.strategy not in STRATEGIES:
            raise ValueError(f"strategy: expected one of {', '.join(STRATEGIES)}, got {self.strategy!r}")
        if self.strategy == "ecms" and self.coupling != "rear_axle":
            raise ValueError("strategy: ecms needs coupling: rear_axle (a belted machine cannot drive alone)")
        check_range("soc_low", self.soc_low, lo=0.0, hi=1.0)
        check_range("soc_high", self.soc_high, lo=self.soc_low, hi=1.0)
        check_range("belt_ratio", self.belt_ratio, lo=0.0, lo_open=True)
        check_range("engine_min_power_kw", self.engine_min_power_kw, lo=0.0)
        check_range("braking_engine_off_s", self.braking_engine_off_s, lo=0.0)
        check_range("engine_min_on_s", self.engine_min_on_s, lo=0.0)
        check_range("demand_high_hysteresis_kw", self.demand_high_hysteresis_kw, lo=0.0)

    @property
    def electric_drive(self) -> bool:
        """Whether the machine can drive the car with the engine off (not when belted to it)."""
        return self.coupling == "rear_axle"


@dataclass(frozen=True)
class BsfcLine:
    """The minimum-BSFC line: for each engine speed (rad/s) the torque (N·m) of best efficiency."""

    speed_rad_per_s: np.ndarray
    torque_nm: np.ndarray
    _table: Table1D = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_table", Table1D(self.speed_rad_per_s, self.torque_nm))  # type: ignore[arg-type]

    def torque_at(self, speed_rad_per_s: float) -> float:
        """``np.interp`` of the line at one speed (:class:`ecus.interp.Table1D`, the same value)."""
        return self._table(speed_rad_per_s)


def min_bsfc_line(p: eng.EngineParams, n_speeds: int = 60, n_torques: int = 400) -> BsfcLine:
    """Computed from the engine model (its calibration included): at each speed from idle to redline
    the smallest torque of the highest efficiency up to WOT (with docs/models.md §3 the torque at the bmep
    of peak efficiency, capped by WOT)."""
    speeds = np.linspace(p.idle_rad_per_s, p.redline_rad_per_s, n_speeds)
    torques = np.empty(n_speeds)
    for i, w in enumerate(speeds):
        t_grid = np.linspace(0.0, eng.wot_torque_nm(p, w), n_torques + 1)[1:]
        eff = np.array([eng.fuel_power_w(p, t, w, False) for t in t_grid])
        eff = t_grid * w / eff
        torques[i] = t_grid[int(np.argmax(eff >= eff.max() - 1e-9))]
    return BsfcLine(speeds, torques)


def launch_speed_rad_per_s(p: eng.EngineParams, floor_w: float, step_rad_per_s: float = 0.5) -> float:
    """The lowest engine speed (at least idle) at which WOT makes ``floor_w``: a through-the-road car's
    engine turns at least this fast while the launch device slips, so that it can run at its floor
    from rest (the converter lets the engine turn faster than the gearbox input)."""
    w = p.idle_rad_per_s
    while w < p.redline_rad_per_s and eng.wot_torque_nm(p, w) * w < floor_w:
        w += step_rad_per_s
    return w


class Situation(NamedTuple):
    """What the HVSC knows this tick (forces at the wheels, N; torques at the shafts, N·m). A named tuple,
    not a dataclass: one is made every step, and a tuple is made without a Python-level ``__init__``."""

    demand_n: float            # driver's propelling demand (>= 0)
    speed_m_per_s: float
    engine_rad_per_s: float    # the engine's speed were it on (gearbox input, at least idle)
    k_e: float                 # wheel force per engine N·m in the present gear
    k_m: float                 # wheel force per machine N·m
    engine_wot_nm: float
    motor_propel_nm: float     # machine torque available now, both ways (>= 0)
    motor_regen_nm: float
    bsfc_nm: float             # minimum-BSFC torque at the engine speed
    floor_nm: float            # the engine's 10 kW floor at its speed


def demand_is_high(s: Situation, threshold_w: float, electric_drive: bool) -> bool:
    """``demand_assist``: above the wheel-power threshold (the machine's peak shaft power), or more
    force than the machine alone could give."""
    if s.demand_n * s.speed_m_per_s > threshold_w:
        return True
    return electric_drive and s.demand_n > s.k_m * s.motor_propel_nm


def bsfc_line_short(s: Situation) -> bool:
    """The demand cannot be met with the engine on its minimum-BSFC line (at least its floor, at most
    WOT) and the machine assisting to its limit (the study's 3.8: "a high demand state is entered")."""
    engine = _clip(s.bsfc_nm, s.floor_nm, s.engine_wot_nm) if engine_feasible(s) else 0.0
    return s.demand_n > s.k_e * engine + s.k_m * s.motor_propel_nm + 1e-6


def five_modes_high(s: Situation, threshold_w: float, soc_low: bool, electric_drive: bool) -> bool:
    """``five_modes``: above the cycle's wheel-power threshold, or where the low-demand mode of the SOC
    state cannot meet the demand (SOC low: the engine on its line + the machine; SOC high: the machine
    alone, where it can drive alone)."""
    if s.demand_n * s.speed_m_per_s > threshold_w:
        return True
    if soc_low or not electric_drive:
        return bsfc_line_short(s)
    return s.demand_n > s.k_m * s.motor_propel_nm + 1e-6


def engine_feasible(s: Situation) -> bool:
    """The engine can make its floor power at this speed (WOT permitting)."""
    return s.engine_wot_nm >= s.floor_nm and s.k_e > 0.0


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else (hi if x > hi else x)


def machine_rest_nm(s: Situation, engine_nm: float) -> float:
    """The machine's torque that makes up the demand beside ``engine_nm``, within its limits."""
    return _clip((s.demand_n - s.k_e * engine_nm) / s.k_m, -s.motor_regen_nm, s.motor_propel_nm)


def split_nm(mode: int, s: Situation) -> tuple[float, float]:
    """``(engine, machine)`` torques of a propelling mode (1-4), engine 0 = off. A mode whose engine
    floor cannot be absorbed falls back to electric drive (the caller reports mode 1)."""
    if mode == ELECTRIC:
        return 0.0, _clip(s.demand_n / s.k_m, 0.0, s.motor_propel_nm)
    floor, wot = s.floor_nm, s.engine_wot_nm
    if mode == BSFC_LOAD:
        # on the line, less where the machine cannot take the surplus; never under the floor
        absorb_n = s.demand_n + s.k_m * s.motor_regen_nm
        engine = _clip(min(s.bsfc_nm, absorb_n / s.k_e), floor, wot)
    elif mode == ENGINE_FIRST:
        engine = _clip(s.demand_n / s.k_e, floor, wot)
    else:  # MOTOR_FIRST
        rest_n = s.demand_n - s.k_m * s.motor_propel_nm
        engine = _clip(rest_n / s.k_e, floor, wot)
    return engine, machine_rest_nm(s, engine)


def surplus_absorbable(s: Situation, engine_nm: float) -> bool:
    """The wheels and the machine can take the engine's torque (no need to brake it away)."""
    return s.k_e * engine_nm <= s.demand_n + s.k_m * s.motor_regen_nm + 1e-6


def braking_split(s: Situation, brake_demand_n: float, regen_share: float, engine_nm: float
                  ) -> tuple[float, float]:
    """``(machine torque <= 0, friction force >= 0)`` while braking with the engine at ``engine_nm``
    (0 = off): regeneration first, ``regen_share`` of the brake demand plus whatever the engine
    pushes, within the machine's regen torque; the friction brakes take the rest."""
    want_n = regen_share * brake_demand_n + s.k_e * engine_nm
    machine = -min(s.motor_regen_nm, want_n / s.k_m) if s.k_m > 0.0 else 0.0
    friction = max(0.0, brake_demand_n + s.k_e * engine_nm + machine * s.k_m)
    return machine, friction


def choose_mode(soc_low: bool, high_demand: bool) -> int:
    """The propelling mode of docs/models.md §11."""
    if high_demand:
        return ENGINE_FIRST if soc_low else MOTOR_FIRST
    return BSFC_LOAD if soc_low else ELECTRIC
