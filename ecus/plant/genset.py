"""The genset of a series hybrid (engine + generator on one shaft), as pure functions, and the GCU ECU.

The engine (docs/models.md §3) drives the generator (the machine model of §5 with
its own torque limit, ``ecus.plant.motor``) directly, 1:1: the engine's
redline (6500 rpm, 681 rad/s) is below the generator's ω_max (838 rad/s).
The shaft torque available at a speed is the smaller of the engine's WOT and
the generator's envelope; the generator's continuous rating bounds the shaft
power the genset is run at for long (docs/models.md §10, §11).

Electrical output at a shaft torque T (engine side, > 0) and speed ω is
T·ω − P_loss,gen(T, ω); combined efficiency = output / fuel power. The
operating line (for each electrical power, the speed and torque of best
combined efficiency) and the best point overall are computed from the two
models, never typed: ``operating_line``.

The GCU is quasi-static (no shaft inertia): when the HVSC runs the genset,
the engine governor holds the requested speed and the generator takes the
requested torque (torque control), within the shaft limit. A start or stop
costs no fuel (docs/models.md §11). Energy is booked in the GCU, all of it on one
shaft: fuel − engine loss = shaft energy; shaft − generator loss = electrical
output, which the BMS sees as ``GCU_Power.GenDcPower`` (negative = delivered).
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar

import numpy as np

from ecus.frames import Frames, Layout
from ecus.plant import engine as eng
from ecus.plant import motor as mot
from ecus.supervision import RampTo, Reaction, torque_ramp
from ecus.units import RPM_PER_RAD_PER_S

OFF, RUNNING = 0, 2          # GCU_Fuel.GensetState
MODE_OFF, MODE_TORQUE = 0, 1  # HVSC_GenCmd.GenControlMode


def speed_range_rad_per_s(e: eng.EngineParams, g: mot.MotorParams) -> tuple[float, float]:
    """Shaft speeds the genset may run at: engine idle to the lower of redline and the generator's ω_max."""
    return e.idle_rad_per_s, min(e.redline_rad_per_s, g.speed_max_rad_per_s)


def shaft_torque_max_nm(e: eng.EngineParams, g: mot.MotorParams, speed_rad_per_s: float) -> float:
    """Largest shaft torque at a speed: engine WOT and the generator's envelope."""
    return min(eng.wot_torque_nm(e, speed_rad_per_s), mot.torque_max_nm(g, speed_rad_per_s))


def electric_power_w(g: mot.MotorParams, torque_nm, speed_rad_per_s):
    """Electrical output (W) for an engine torque T > 0 at a speed: T·ω − generator loss."""
    return torque_nm * speed_rad_per_s - mot.loss_w(g, torque_nm, speed_rad_per_s)


def torque_for_power_nm(g: mot.MotorParams, power_w: float, speed_rad_per_s: float) -> float:
    """Shaft torque giving ``power_w`` of electrical output at a speed (inf if the speed cannot):
    the small root of a·T² − ω·T + (P + b) = 0, the generator's loss being a·T² + b(ω)."""
    a, b = mot._loss_terms(g, speed_rad_per_s)
    disc = speed_rad_per_s * speed_rad_per_s - 4.0 * a * (power_w + b)
    if disc < 0.0:
        return float("inf")
    return (speed_rad_per_s - disc ** 0.5) / (2.0 * a)


@dataclass(frozen=True)
class OperatingLine:
    """Best-efficiency points by electrical power: ``power_w[i]`` is made at ``speed_rad_per_s[i]``,
    ``torque_nm[i]`` for ``fuel_w[i]``. ``best`` indexes the point of best combined efficiency."""

    power_w: tuple[float, ...]
    speed_rad_per_s: tuple[float, ...]
    torque_nm: tuple[float, ...]
    fuel_w: tuple[float, ...]
    best: int

    @property
    def efficiency(self) -> tuple[float, ...]:
        return tuple(p / f for p, f in zip(self.power_w, self.fuel_w))

    @property
    def best_power_w(self) -> float:
        return self.power_w[self.best]

    @property
    def max_power_w(self) -> float:
        return self.power_w[-1]

    def point(self, power_w: float) -> tuple[float, float]:
        """``(speed, torque)`` for an electrical power, linear between the line's points (clipped)."""
        p, w, t = self.power_w, self.speed_rad_per_s, self.torque_nm
        i = bisect_right(p, power_w)
        if i == 0:
            return w[0], t[0]
        if i == len(p):
            return w[-1], t[-1]
        f = (power_w - p[i - 1]) / (p[i] - p[i - 1])
        return w[i - 1] + f * (w[i] - w[i - 1]), t[i - 1] + f * (t[i] - t[i - 1])


@lru_cache(maxsize=16)
def operating_line(e: eng.EngineParams, g: mot.MotorParams, n_power: int = 80,
                   n_speed: int = 120) -> OperatingLine:
    """For electrical powers up to what the continuous rating allows (the peak curve without one),
    the shaft speed of best combined efficiency (engine fuel model with its calibration × generator
    loss map) on a grid of ``n_speed`` speeds from idle to the top of the speed range."""
    lo, hi = speed_range_rad_per_s(e, g)
    speeds = np.linspace(lo, hi, n_speed)
    shaft_max_w = 1000.0 * (g.continuous_power_kw or g.power_max_kw)
    t_max = [min(shaft_torque_max_nm(e, g, w), shaft_max_w / w) for w in speeds]
    p_top = max(electric_power_w(g, t, w) for t, w in zip(t_max, speeds))
    powers, line_w, line_t, line_f = [], [], [], []
    for p in np.linspace(p_top / n_power, p_top, n_power):
        best = None
        for w, tm in zip(speeds, t_max):
            t = torque_for_power_nm(g, float(p), float(w))
            if t <= float(tm):  # tm may be a numpy float (a numpy bool, which mypyc rejects as bool; float() is exact)
                f = eng.fuel_power_w(e, t, float(w), near_zero=False)
                if best is None or f < best[2]:
                    best = (float(w), t, f)
        if best is not None:
            powers.append(float(p))
            line_w.append(best[0])
            line_t.append(best[1])
            line_f.append(best[2])
    eff = [p / f for p, f in zip(powers, line_f)]
    return OperatingLine(tuple(powers), tuple(line_w), tuple(line_t), tuple(line_f), int(np.argmax(eff)))


@dataclass
class GensetState:
    on: bool = False
    speed_rad_per_s: float = 0.0
    torque_nm: float = 0.0       # engine torque on the shaft (the generator takes −torque_nm)
    fuel_w: float = 0.0
    dc_w: float = 0.0            # generator DC power, + = drawn from the bus (standby), − = delivered
    fuel_j: float = 0.0
    shaft_j: float = 0.0
    gen_loss_j: float = 0.0
    dc_j: float = 0.0            # ∫ dc_w dt (negative: energy delivered to the bus)
    on_s: float = 0.0
    starts: int = 0


def step(e: eng.EngineParams, g: mot.MotorParams, s: GensetState, on: bool, speed_req_rad_per_s: float,
         gen_torque_req_nm: float, dt_s: float) -> GensetState:
    """``dt_s`` of the genset at a speed request and a generator torque request (− = generating)."""
    if not on:
        return GensetState(False, 0.0, 0.0, 0.0, 0.0, s.fuel_j, s.shaft_j, s.gen_loss_j, s.dc_j, s.on_s, s.starts)
    lo, hi = speed_range_rad_per_s(e, g)
    w = min(max(speed_req_rad_per_s, lo), hi)
    torque = min(max(-gen_torque_req_nm, 0.0), shaft_torque_max_nm(e, g, w))
    fuel_w = eng.fuel_power_w(e, torque, w, near_zero=torque <= 0.0)
    loss = mot.loss_w(g, torque, w)
    dc = -torque * w + loss
    return GensetState(True, w, torque, fuel_w, dc, s.fuel_j + fuel_w * dt_s, s.shaft_j + torque * w * dt_s,
                       s.gen_loss_j + loss * dt_s, s.dc_j + dc * dt_s, s.on_s + dt_s, s.starts + (not s.on))


class GcuEcu:
    """GCU node: the genset. Runs when ``EngineOnReq`` is set, at ``EngineSpeedReq``, the generator
    taking ``GenTorqueReq`` (torque control); reports speed, torque, the torque available, the
    electrical power on the bus (``GCU_Power``, the BMS's load) and the fuel rate."""

    node = "GCU"
    period_s = 0.01
    tx: ClassVar[Layout] = {"GCU_Status": ("GenSpeed", "GenTorque", "GenTorqueMax"), "GCU_Power": ("GenDcPower",),
                            "GCU_Fuel": ("GensetFuelRate", "GensetState")}
    rx: ClassVar[Layout] = {"HVSC_EngineCmd": ("EngineOnReq", "EngineSpeedReq"),
                            "HVSC_GenCmd": ("GenTorqueReq", "GenControlMode")}

    def __init__(self, engine: eng.EngineParams, generator: mot.MotorParams) -> None:
        self.e, self.g = engine, generator
        #: lost commands (``ecus.supervision``): the generator's torque ramps to zero; the engine, still
        #: on or off as it was, falls to its lowest speed
        self.command_reactions: dict[str, Reaction] = {
            "HVSC_GenCmd": torque_ramp("GenTorqueReq", generator.torque_max_nm, "generator torque ramps to zero"),
            "HVSC_EngineCmd": Reaction("genset engine to its lowest speed",
                                       {"EngineSpeedReq": RampTo(0.0, float("inf"))})}
        self.state = GensetState()
        self._out: Frames = {"GCU_Status": {}, "GCU_Power": {}, "GCU_Fuel": {}}

    def step(self, t_s: float, rx) -> dict:
        cmd, gen = rx["HVSC_EngineCmd"], rx["HVSC_GenCmd"]
        on = cmd["EngineOnReq"] >= 1
        torque_req = gen["GenTorqueReq"] if gen["GenControlMode"] == MODE_TORQUE else 0.0
        s = self.state = step(self.e, self.g, self.state, on, cmd["EngineSpeedReq"] / RPM_PER_RAD_PER_S,
                              torque_req, self.period_s)
        status = self._out["GCU_Status"]
        status["GenSpeed"] = s.speed_rad_per_s * RPM_PER_RAD_PER_S
        status["GenTorque"] = -s.torque_nm
        status["GenTorqueMax"] = shaft_torque_max_nm(self.e, self.g, s.speed_rad_per_s) if on else 0.0
        self._out["GCU_Power"]["GenDcPower"] = s.dc_w / 1000.0
        fuel = self._out["GCU_Fuel"]
        fuel["GensetFuelRate"] = eng.fuel_rate_g_per_s(self.e, s.fuel_w)
        fuel["GensetState"] = RUNNING if on else OFF
        return self._out

    def snapshot(self) -> dict[str, float]:
        s = self.state
        return {"on": float(s.on), "speed_rad_per_s": s.speed_rad_per_s, "torque_nm": s.torque_nm,
                "fuel_w": s.fuel_w, "dc_w": s.dc_w, "fuel_j": s.fuel_j, "shaft_j": s.shaft_j,
                "gen_loss_j": s.gen_loss_j, "dc_j": s.dc_j, "on_s": s.on_s, "starts": float(s.starts)}
