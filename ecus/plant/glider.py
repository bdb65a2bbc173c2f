"""The glider (vehicle body): road load, the backward wheel-energy table, and the VDS ECU.

Road load (docs/models.md §1): ``F = f_rot·m·a + Crr·m·g·cos α + ½ρ·CdA·v² + m·g·sin α``.
Functions take SI values and work on scalars or numpy arrays alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ecus.frames import Frames, Layout
from ecus.params import check_range
from ecus.units import AIR_DENSITY_KG_PER_M3, G_M_PER_S2, J_PER_WH, KPH_PER_M_PER_S
from ecus.interp import Table1D
from ecus.supervision import Follow, Reaction


@dataclass(frozen=True)
class GliderParams:
    """Body of the vehicle; ``mass_kg`` is the test mass."""

    mass_kg: float
    gvwr_kg: float
    cda_m2: float
    crr: float
    f_rot: float
    wheel_radius_m: float
    tyre_mu: float | None = None     # adhesion of the driven tyres; None: the tyres never limit the drive
    driven_axle_share: float = 0.6   # the driven axle's share of the weight (front-wheel drive)

    def __post_init__(self) -> None:
        for name in ("mass_kg", "gvwr_kg", "cda_m2", "wheel_radius_m"):
            check_range(name, getattr(self, name), lo=0.0, lo_open=True)
        check_range("crr", self.crr, lo=0.0, hi=0.1)
        check_range("f_rot", self.f_rot, lo=1.0, hi=2.0)
        if self.tyre_mu is not None:
            check_range("tyre_mu", self.tyre_mu, lo=0.0, hi=2.0, lo_open=True)
        check_range("driven_axle_share", self.driven_axle_share, lo=0.0, hi=1.0, lo_open=True)


def traction_limit_n(p: GliderParams) -> float:
    """The largest drive force (N) the driven tyres transmit: μ × the driven axle's share of m·g at
    test mass (docs/models.md §10 rev.); infinite where the vehicle states no ``tyre_mu``."""
    if p.tyre_mu is None:
        return math.inf
    return p.tyre_mu * p.driven_axle_share * p.mass_kg * G_M_PER_S2


def resistance_force_n(p: GliderParams, v_m_per_s, grade=0.0, mass_kg: float | None = None):
    """Rolling + aerodynamic + grade force (N) at speed ``v`` (m/s); grade is a fraction."""
    m = p.mass_kg if mass_kg is None else mass_kg
    alpha = np.arctan(grade)
    return (p.crr * m * G_M_PER_S2 * np.cos(alpha) + 0.5 * AIR_DENSITY_KG_PER_M3 * p.cda_m2 * v_m_per_s ** 2
            + m * G_M_PER_S2 * np.sin(alpha))


def tractive_force_n(p: GliderParams, v_m_per_s, a_m_per_s2, grade=0.0, mass_kg: float | None = None):
    """Force at the wheels (N) to move at ``v`` with acceleration ``a``."""
    m = p.mass_kg if mass_kg is None else mass_kg
    return p.f_rot * m * a_m_per_s2 + resistance_force_n(p, v_m_per_s, grade, m)


def interval_power(p: GliderParams, time_s, speed_m_per_s, grade, mass_kg: float | None = None):
    """Per interval (cycles/README.md convention): ``(dt_s, v_mean, force_n, power_w)``."""
    t, v, gr = (np.asarray(x, dtype=float) for x in (time_s, speed_m_per_s, grade))
    dt = np.diff(t)
    v_mean = 0.5 * (v[1:] + v[:-1])
    force = tractive_force_n(p, v_mean, np.diff(v) / dt, 0.5 * (gr[1:] + gr[:-1]), mass_kg)
    return dt, v_mean, force, force * v_mean


def wheel_energy(p: GliderParams, time_s, speed_m_per_s, grade) -> dict[str, float]:
    """The backward wheel-energy table row of one cycle (the study's glider table)."""
    dt, v_mean, force, power = interval_power(p, time_s, speed_m_per_s, grade)
    v = np.asarray(speed_m_per_s, dtype=float)
    km = float(np.sum(v_mean * dt)) / 1000.0
    pos = power > 0
    return {
        "distance_km": km,
        "positive_wh_per_km": float(np.sum(power[pos] * dt[pos])) / J_PER_WH / km,
        "braking_wh_per_km": float(np.sum(power[~pos] * dt[~pos])) / J_PER_WH / km,
        "net_tractive_wh_per_km": float(np.sum(power * dt)) / J_PER_WH / km,
        "avg_positive_power_kw": float(np.mean(power[pos])) / 1000.0,
        "peak_power_kw": float(np.max(power)) / 1000.0,
        "peak_force_kn": float(np.max(force)) / 1000.0,
        "idle_pct": 100.0 * float(np.mean((v[1:] == 0) & (v[:-1] == 0))),
    }


def launch_power_kw(p: GliderParams, t_m_s: float, v_m_m_per_s: float, mass_kg: float, dt_s: float = 0.1) -> float:
    """Average wheel power (kW) of the launch ``V = V_m·(t/t_m)^0.6`` to ``V_m`` in ``t_m`` s."""
    t = np.arange(0.0, t_m_s + dt_s / 2, dt_s)
    v = v_m_m_per_s * (t / t_m_s) ** 0.6
    dt, _, _, power = interval_power(p, t, v, np.zeros_like(t), mass_kg)
    return float(np.sum(power * dt) / np.sum(dt)) / 1000.0


def steady_power_kw(p: GliderParams, v_m_per_s: float, grade: float, mass_kg: float) -> float:
    """Wheel power (kW) to hold ``v`` on ``grade`` at ``mass_kg``."""
    return float(resistance_force_n(p, v_m_per_s, grade, mass_kg)) * v_m_per_s / 1000.0


@dataclass
class GliderState:
    speed_m_per_s: float = 0.0
    distance_m: float = 0.0
    wheel_pos_j: float = 0.0   # ∫ max(F_tr·v, 0) dt
    wheel_neg_j: float = 0.0   # ∫ min(F_tr·v, 0) dt
    brake_j: float = 0.0       # energy taken by the friction brakes
    accel_m_per_s2: float = 0.0
    wheel_force_n: float = 0.0
    brake_force_n: float = 0.0


def step(p: GliderParams, s: GliderState, drive_force_n: float, brake_force_n: float, grade: float,
         dt_s: float) -> GliderState:
    """Advance the body by ``dt_s`` under a drive force and a friction brake request (N).

    The brake opposes motion and cannot reverse it: at rest it holds the car
    against any drive force up to its request. Speed stays >= 0.
    """
    v0 = s.speed_m_per_s
    m_eff = p.f_rot * p.mass_kg
    alpha = math.atan(grade)
    grade_n = p.mass_kg * G_M_PER_S2 * math.sin(alpha)
    roll_n = p.crr * p.mass_kg * G_M_PER_S2 * math.cos(alpha)
    aero_n = 0.5 * AIR_DENSITY_KG_PER_M3 * p.cda_m2 * v0 * v0
    free_n = drive_force_n - aero_n - grade_n  # before rolling resistance and brake
    if v0 <= 0.0 and abs(free_n) <= roll_n + brake_force_n:
        v1, brake_n = 0.0, brake_force_n  # static: friction holds the car, no energy flows
        wheel_n = drive_force_n - brake_n
    else:
        v1 = v0 + (free_n - roll_n - brake_force_n) / m_eff * dt_s
        brake_n = brake_force_n
        if v1 < 0.0:  # brake and rolling resistance stop the car within the step
            v1 = 0.0
            brake_n = max(0.0, (free_n - roll_n) + m_eff * v0 / dt_s)
        wheel_n = drive_force_n - brake_n
    v_mean = 0.5 * (v0 + v1)
    power_w = wheel_n * v_mean
    return GliderState(
        speed_m_per_s=v1,
        distance_m=s.distance_m + v_mean * dt_s,
        wheel_pos_j=s.wheel_pos_j + max(power_w, 0.0) * dt_s,
        wheel_neg_j=s.wheel_neg_j + min(power_w, 0.0) * dt_s,
        brake_j=s.brake_j + brake_n * v_mean * dt_s,
        accel_m_per_s2=(v1 - v0) / dt_s,
        wheel_force_n=wheel_n,
        brake_force_n=brake_n,
    )


class GliderEcu:
    """VDS node: integrates the body under the wheel torques and brake it receives.

    Wheel torque sources are ``(message, signal, ratio)``: torque × ratio / r is
    the force at the wheels (the glider's ideal drive is a wheel-hub actuator,
    ratio 1). ``pedal_brake_n``: the friction brake force at full brake pedal when the brake command
    is lost (the hydraulic fallback: the brakes follow the driver's pedal; None: no fallback).
    """

    node = "VDS"
    period_s = 0.01
    tx: ClassVar[Layout] = {"VDS_Status": ("VehicleSpeed", "WheelForce", "BrakeForce"),
                            "VDS_Motion": ("Odometer", "VehicleAccel")}

    def __init__(self, params: GliderParams, cycle, torque_sources: tuple[tuple[str, str, float], ...],
                 pedal_brake_n: float | None = None) -> None:
        self.p = params
        self.sources = torque_sources
        self.rx: Layout = {"HVSC_BrakeCmd": ("FrictionBrakeReq",)}
        self.command_reactions: dict[str, Reaction] = {}
        if pedal_brake_n is not None:
            self.rx["DRIVER_Pedals"] = ("BrakePedalPos",)
            self.command_reactions["HVSC_BrakeCmd"] = Reaction(
                "friction brakes follow the brake pedal (hydraulic fallback)",
                {"FrictionBrakeReq": Follow("DRIVER_Pedals", "BrakePedalPos", pedal_brake_n / 100.0)})
        for msg, sig, _ in torque_sources:
            self.rx[msg] = (*self.rx.get(msg, ()), sig)
        self._grade = Table1D(cycle.time_s, cycle.grade)
        self._flat = not any(self._grade.ys)
        self.state = GliderState()
        self._out: Frames = {"VDS_Status": {}, "VDS_Motion": {}}

    def _grade_at(self, t_s: float) -> float:
        return 0.0 if self._flat else self._grade(t_s)

    def step(self, t_s: float, rx) -> dict:
        torque_nm = 0.0
        for msg, sig, ratio in self.sources:
            torque_nm += rx[msg][sig] * ratio
        s = self.state = step(self.p, self.state, torque_nm / self.p.wheel_radius_m,
                              rx["HVSC_BrakeCmd"]["FrictionBrakeReq"], self._grade_at(t_s), self.period_s)
        status, motion = self._out["VDS_Status"], self._out["VDS_Motion"]
        status["VehicleSpeed"] = s.speed_m_per_s * KPH_PER_M_PER_S
        status["WheelForce"] = s.wheel_force_n
        status["BrakeForce"] = s.brake_force_n
        motion["Odometer"] = s.distance_m
        motion["VehicleAccel"] = s.accel_m_per_s2
        return self._out

    def snapshot(self) -> dict[str, float]:
        s = self.state
        return {"speed_m_per_s": s.speed_m_per_s, "distance_m": s.distance_m,
                "wheel_pos_j": s.wheel_pos_j, "wheel_neg_j": s.wheel_neg_j, "brake_j": s.brake_j}
