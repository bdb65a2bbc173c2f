"""Six-speed automatic: ratios, speed-window shift schedules, launch slip, redline protection; the TCM ECU.

Gear n is used from its upshift speed (mph) to the next one (docs/models.md §4);
if the next gear's engine speed would pass redline the gearbox shifts up early.
Kick-down: with the accelerator at or above ``kickdown_pedal_pct`` the TCM
uses the acceleration schedule, as an automatic does under full pedal, until
the pedal falls ``KICKDOWN_HYSTERESIS_PCT`` below it (no gear hunting).
Below the first gear's idle speed the launch device slips: the engine turns
at idle while the gearbox input follows the wheels. The spec asks for no extra
loss there, so the device conserves power (a torque converter without slip
loss): gearbox input torque = engine torque × ω_engine/ω_input, up to
``launch_torque_ratio`` (a converter's stall torque ratio); only beyond that
cap does slip dissipate, and that is counted as driveline loss.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

from ecus.frames import Frames, Layout
from ecus.params import check_range
from ecus.plant.driveline import DrivelineParams, output_torque_nm, output_torques_nm
from ecus.units import KPH_PER_M_PER_S, M_PER_S_PER_MPH, RPM_PER_RAD_PER_S

SCHEDULES = ("udds", "hwfet", "us06", "acceleration")
KICKDOWN_HYSTERESIS_PCT = 15.0


@dataclass(frozen=True)
class ShiftSchedules:
    """Upshift speeds (mph) into gears 2..n, per cycle, and for the acceleration test."""

    udds: tuple[float, ...]
    hwfet: tuple[float, ...]
    us06: tuple[float, ...]
    acceleration: tuple[float, ...]

    def __post_init__(self) -> None:
        for name in SCHEDULES:
            speeds = getattr(self, name)
            if any(b <= a for a, b in zip(speeds, speeds[1:])) or any(s <= 0 for s in speeds):
                raise ValueError(f"{name}: upshift speeds must be positive and increasing, got {list(speeds)}")


@dataclass(frozen=True)
class GearboxParams:
    ratios: tuple[float, ...]
    final_drive: float
    shift_mph: ShiftSchedules
    driveline: DrivelineParams
    launch_torque_ratio: float = 2.0
    kickdown_pedal_pct: float = 95.0

    def __post_init__(self) -> None:
        check_range("launch_torque_ratio", self.launch_torque_ratio, lo=1.0)
        check_range("kickdown_pedal_pct", self.kickdown_pedal_pct, lo=0.0, hi=100.0)
        if not self.ratios or any(r <= 0 for r in self.ratios):
            raise ValueError(f"ratios: expected a list of positive ratios, got {list(self.ratios)}")
        check_range("final_drive", self.final_drive, lo=0.0, lo_open=True)
        for name in SCHEDULES:
            n = len(getattr(self.shift_mph, name))
            if n != len(self.ratios) - 1:
                raise ValueError(f"shift_mph.{name}: expected {len(self.ratios) - 1} upshift speeds for "
                                 f"{len(self.ratios)} gears, got {n}")


def schedule_for(cycle_name: str) -> str:
    """The shift schedule of a cycle; user cycles use the UDDS schedule."""
    return cycle_name if cycle_name in SCHEDULES else "udds"


def overall_ratio(p: GearboxParams, gear: int) -> float:
    return p.ratios[gear - 1] * p.final_drive


def launch_multiplication(p: GearboxParams, engine_rad_per_s: float, input_rad_per_s: float) -> float:
    """Torque multiplication of the slipping launch device (1 when locked)."""
    if input_rad_per_s >= engine_rad_per_s:
        return 1.0
    if input_rad_per_s * p.launch_torque_ratio <= engine_rad_per_s:
        return p.launch_torque_ratio
    return engine_rad_per_s / input_rad_per_s


def wheel_torque_nm(p: GearboxParams, gear: int, engine_nm: float, engine_rad_per_s: float,
                    input_rad_per_s: float) -> float:
    """Torque at the wheels (N·m) for an engine torque at its speed in a gear, the gearbox input turning
    at ``input_rad_per_s``: through the slipping launch device, less the driveline's loss."""
    ratio = overall_ratio(p, gear)
    k = launch_multiplication(p, engine_rad_per_s, input_rad_per_s)
    return output_torque_nm(p.driveline, engine_nm * k, engine_rad_per_s / k, ratio)


def wheel_torques_nm(p: GearboxParams, gear: int, engine_nm: Sequence[float], engine_rad_per_s: float,
                     input_rad_per_s: float) -> list[float]:
    """``wheel_torque_nm`` (N·m) of many engine torques (N·m) at one engine and input speed (rad/s):
    the same floats, element by element."""
    ratio = overall_ratio(p, gear)
    k = launch_multiplication(p, engine_rad_per_s, input_rad_per_s)
    return output_torques_nm(p.driveline, [t * k for t in engine_nm], engine_rad_per_s / k, ratio)


def select_gear(p: GearboxParams, schedule: str, speed_m_per_s: float, wheel_radius_m: float,
                redline_rad_per_s: float) -> int:
    """Gear from the speed windows, shifted up early where the engine would pass redline."""
    mph = speed_m_per_s / M_PER_S_PER_MPH
    gear = 1 + sum(1 for s in getattr(p.shift_mph, schedule) if mph >= s)
    wheel = speed_m_per_s / wheel_radius_m
    while gear < len(p.ratios) and wheel * overall_ratio(p, gear) > redline_rad_per_s:
        gear += 1
    return gear


class ShiftLogic:
    """The TCM's gear choice: the cycle's schedule, or the acceleration schedule under kick-down
    (with its hysteresis), shifted up early before redline. Kept apart so that a controller can run
    the same logic on the same inputs (the parallel HVSC's copy of the TCM's schedule)."""

    def __init__(self, params: GearboxParams, wheel_radius_m: float, redline_rad_per_s: float,
                 cycle_name: str) -> None:
        self.p = params
        self.r = wheel_radius_m
        self.redline = redline_rad_per_s
        self.schedule = schedule_for(cycle_name)
        self.kickdown = False

    def update(self, speed_m_per_s: float, accel_pedal_pct: float) -> int:
        threshold = self.p.kickdown_pedal_pct
        self.kickdown = accel_pedal_pct >= threshold or (self.kickdown and accel_pedal_pct
                                                          > threshold - KICKDOWN_HYSTERESIS_PCT)
        schedule = "acceleration" if self.kickdown else self.schedule
        return select_gear(self.p, schedule, speed_m_per_s, self.r, self.redline)


@dataclass
class GearboxState:
    gear: int = 1
    kickdown: bool = False
    input_j: float = 0.0   # engine side
    output_j: float = 0.0  # at the wheels
    output_torque_nm: float = 0.0


class GearboxEcu:
    """TCM node: picks the gear, reports the engine (input) speed and the wheel torque after losses."""

    node = "TCM"
    period_s = 0.01
    tx: ClassVar[Layout] = {"TCM_Status": ("GearActual", "ShiftInProgress", "OutputTorque", "InputSpeed")}
    rx: ClassVar[Layout] = {"ECM_Status": ("EngineSpeed", "EngineTorque"), "VDS_Status": ("VehicleSpeed",),
                            "DRIVER_Pedals": ("AccelPedalPos",)}

    def __init__(self, params: GearboxParams, wheel_radius_m: float, idle_rad_per_s: float,
                 redline_rad_per_s: float, cycle_name: str, wheel_torque_max_nm: float = math.inf) -> None:
        """``wheel_torque_max_nm``: what the tyres transmit (N·m at the wheels); the excess slips and is
        booked as driveline loss (its input is counted, its output is not)."""
        self.p = params
        self.wheel_max = wheel_torque_max_nm
        self.r = wheel_radius_m
        self.idle = idle_rad_per_s
        self.redline = redline_rad_per_s
        self.shifts = ShiftLogic(params, wheel_radius_m, redline_rad_per_s, cycle_name)
        self.state = GearboxState()
        self._out: Frames = {"TCM_Status": {"ShiftInProgress": 0}}

    def input_torque_nm(self, rx, engine_rad_per_s: float) -> float:
        """Torque at the gearbox input (N·m): the engine's. A gearbox with a second input overrides this."""
        return rx["ECM_Status"]["EngineTorque"]

    def step(self, t_s: float, rx) -> dict:
        s, dt = self.state, self.period_s
        v = rx["VDS_Status"]["VehicleSpeed"] / KPH_PER_M_PER_S
        gear = s.gear = self.shifts.update(v, rx["DRIVER_Pedals"]["AccelPedalPos"])
        s.kickdown = self.shifts.kickdown
        ratio = overall_ratio(self.p, gear)
        wheel = v / self.r
        w_e = rx["ECM_Status"]["EngineSpeed"] / RPM_PER_RAD_PER_S
        t_in = self.input_torque_nm(rx, w_e)
        # the launch device's multiplication is 1 with the engine off: input speed >= 0 = w_e
        t_wheel = wheel_torque_nm(self.p, gear, t_in, w_e, wheel * ratio)
        t_wheel = s.output_torque_nm = max(min(t_wheel, self.wheel_max), -self.wheel_max)
        s.input_j += t_in * w_e * dt
        s.output_j += t_wheel * wheel * dt
        out = self._out["TCM_Status"]
        out["GearActual"] = gear
        out["OutputTorque"] = t_wheel
        out["InputSpeed"] = max(wheel * ratio, self.idle) * RPM_PER_RAD_PER_S
        return self._out

    def snapshot(self) -> dict[str, float]:
        s = self.state
        return {"gear": s.gear, "input_j": s.input_j, "output_j": s.output_j}
