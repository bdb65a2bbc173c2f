"""The electric machine (docs/models.md §2, §5) as pure functions, and the MCU ECU.

Torque limit: ``T_pk`` up to base speed ``P_pk / T_pk``, constant power
``P_pk`` above it, nothing beyond ``ω_max``; the same envelope both ways
(propelling and regenerating). Loss map (W), scaled from a reference machine
by ``T_max·ω_max / (T_ref·ω_ref)``::

    P_loss = s · ( k_c·T_ref²·(T/T_max)² + k_i·ω_ref·(ω/ω_max) + k_w·ω_ref³·(ω/ω_max)³ + C )

A machine asked for zero torque is off and loses nothing (docs/models.md §5 rev.:
the study's map has "a valley when there is no power output demand. This
indicates the motor is off"); any other torque pays the whole map, the
constant ``C`` (inverter) and the spin terms included. The same rule holds
for every machine (traction motors, the generator, the BAS and PTTR machines).
Electrical (DC) power = T·ω + P_loss for either sign of T·ω, so in the regen
corner, where the losses exceed the mechanical input, the machine draws from
the bus while braking: that is modelled, not hidden. The functions are plain
arithmetic on floats or numpy arrays; the same machine model serves the
generator and the hybrids' motors with other parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ecus.frames import Frames, Layout
from ecus.params import check_range
from ecus.supervision import Reaction, torque_ramp
from ecus.units import KPH_PER_M_PER_S, RPM_PER_RAD_PER_S


@dataclass(frozen=True)
class MotorParams:
    """A torque-speed machine: envelope (``torque_max_nm``, ``power_max_kw``, ``speed_max_rad_per_s``)
    and the reference machine its loss map is scaled from (UQM 125 defaults, docs/models.md §5)."""

    torque_max_nm: float
    power_max_kw: float
    speed_max_rad_per_s: float
    loss_k_c: float = 0.12                    # copper: W per (N·m)² at the reference torque
    loss_k_i: float = 0.01                    # iron
    loss_k_w: float = 1.2e-5                  # windage
    loss_c_w: float = 600.0                   # standby (inverter), W
    loss_torque_ref_nm: float = 300.0
    loss_speed_ref_rad_per_s: float = 838.0
    continuous_power_kw: float | None = None  # for gradeability; None = the peak curve (no thermal model)

    def __post_init__(self) -> None:
        for name in ("torque_max_nm", "power_max_kw", "speed_max_rad_per_s", "loss_torque_ref_nm",
                     "loss_speed_ref_rad_per_s"):
            check_range(name, getattr(self, name), lo=0.0, lo_open=True)
        for name in ("loss_k_c", "loss_k_i", "loss_k_w", "loss_c_w"):
            check_range(name, getattr(self, name), lo=0.0)
        if self.base_speed_rad_per_s > self.speed_max_rad_per_s:
            raise ValueError(f"power_max_kw: base speed power_max_kw / torque_max_nm = "
                             f"{self.base_speed_rad_per_s:.1f} rad/s exceeds speed_max_rad_per_s "
                             f"{self.speed_max_rad_per_s:g}")
        if self.continuous_power_kw is not None:
            check_range("continuous_power_kw", self.continuous_power_kw, lo=0.0, hi=self.power_max_kw,
                        lo_open=True)

    @property
    def base_speed_rad_per_s(self) -> float:
        return self.power_max_kw * 1000.0 / self.torque_max_nm

    @property
    def loss_scale(self) -> float:
        return self.torque_max_nm * self.speed_max_rad_per_s / (self.loss_torque_ref_nm
                                                                * self.loss_speed_ref_rad_per_s)


def torque_max_nm(p: MotorParams, speed_rad_per_s: float) -> float:
    """Torque magnitude available at a speed, either direction: T_pk, then P_pk/|ω|, 0 above ω_max."""
    w = abs(speed_rad_per_s)
    if w > p.speed_max_rad_per_s:
        return 0.0
    if w * p.torque_max_nm <= p.power_max_kw * 1000.0:
        return p.torque_max_nm
    return p.power_max_kw * 1000.0 / w


def torque_max_curve_nm(p: MotorParams, speed_rad_per_s):
    """``torque_max_nm`` over an array of speeds."""
    w = np.abs(np.asarray(speed_rad_per_s, dtype=float))
    t = np.minimum(p.torque_max_nm, p.power_max_kw * 1000.0 / np.maximum(w, 1e-12))
    return np.where(w > p.speed_max_rad_per_s, 0.0, t)


def _loss_terms(p: MotorParams, speed_rad_per_s):
    """``(a, b)``: P_loss = a·T² + b(ω), both in W (``b`` includes the standby loss)."""
    x = abs(speed_rad_per_s) / p.speed_max_rad_per_s
    s, w_ref = p.loss_scale, p.loss_speed_ref_rad_per_s
    a = s * p.loss_k_c * p.loss_torque_ref_nm ** 2 / p.torque_max_nm ** 2
    b = s * (p.loss_k_i * w_ref * x + p.loss_k_w * w_ref ** 3 * x * x * x + p.loss_c_w)
    return a, b


def loss_w(p: MotorParams, torque_nm, speed_rad_per_s):
    """Machine + inverter loss (W) at a shaft torque and speed (either sign of torque); 0 at zero torque
    (the machine is off)."""
    a, b = _loss_terms(p, speed_rad_per_s)
    loss = a * torque_nm * torque_nm + b
    if isinstance(loss, np.ndarray):
        return np.where(np.asarray(torque_nm) != 0.0, loss, 0.0)
    return loss if torque_nm != 0.0 else 0.0


def dc_power_w(p: MotorParams, torque_nm, speed_rad_per_s):
    """Electrical power drawn from the bus (W, negative = delivered to it): T·ω + P_loss."""
    return torque_nm * speed_rad_per_s + loss_w(p, torque_nm, speed_rad_per_s)


def dc_powers_w(p: MotorParams, torques_nm, speed_rad_per_s: float) -> list[float]:
    """``dc_power_w`` (W) of many torques (N·m) at one speed (rad/s), the loss terms worked out once:
    the same floats, element by element."""
    a, b = _loss_terms(p, speed_rad_per_s)
    w = speed_rad_per_s
    return [t * w + (a * t * t + b if t != 0.0 else 0.0) for t in torques_nm]


def efficiency(p: MotorParams, torque_nm, speed_rad_per_s):
    """Propel η = Tω/(Tω + P_loss); regen η = (Tω + P_loss)/(Tω), negative in the regen corner.
    NaN where the shaft power is zero."""
    mech = np.asarray(torque_nm * speed_rad_per_s, dtype=float)
    dc = mech + loss_w(p, torque_nm, speed_rad_per_s)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(mech > 0.0, mech / dc, np.where(mech < 0.0, dc / mech, np.nan))


def propel_torque_for_dc_nm(p: MotorParams, speed_rad_per_s: float, budget_w: float) -> float:
    """Largest torque >= 0 drawing at most ``budget_w`` from the bus at a speed (0 if even zero
    torque, the standby loss, draws more). DC(T) = a·T² + ω·T + b rises with T for ω >= 0."""
    w = abs(speed_rad_per_s)
    a, b = _loss_terms(p, w)
    if budget_w <= b:
        return 0.0
    return (math.sqrt(w * w + 4.0 * a * (budget_w - b)) - w) / (2.0 * a)


def regen_torque_for_dc_nm(p: MotorParams, speed_rad_per_s: float, budget_w: float) -> float:
    """Largest braking torque magnitude returning at most ``budget_w`` (>= 0) to the bus at a speed;
    ``inf`` where the machine can never return that much (at low speed the losses eat it)."""
    w = abs(speed_rad_per_s)
    a, b = _loss_terms(p, w)
    disc = w * w - 4.0 * a * (b + budget_w)
    if disc <= 0.0:
        return math.inf
    return (w - math.sqrt(disc)) / (2.0 * a)


def torque_limits_for_dc_nm(p: MotorParams, speed_rad_per_s: float, discharge_w: float,
                            charge_w: float) -> tuple[float, float]:
    """``(propel, regen)`` torque magnitudes within the envelope and within a DC power window
    ``[-charge_w, discharge_w]`` at the machine's terminals (``charge_w`` >= 0)."""
    t_env = torque_max_nm(p, speed_rad_per_s)
    return (min(t_env, propel_torque_for_dc_nm(p, speed_rad_per_s, discharge_w)),
            min(t_env, regen_torque_for_dc_nm(p, speed_rad_per_s, max(charge_w, 0.0))))


@dataclass
class MotorState:
    speed_rad_per_s: float = 0.0
    torque_nm: float = 0.0
    dc_w: float = 0.0
    mech_pos_j: float = 0.0    # ∫ max(T·ω, 0) dt, shaft energy delivered
    mech_neg_j: float = 0.0    # ∫ min(T·ω, 0) dt, shaft energy absorbed (regen)
    dc_pos_j: float = 0.0      # ∫ max(P_dc, 0) dt, drawn from the bus
    dc_neg_j: float = 0.0      # ∫ min(P_dc, 0) dt, returned to the bus
    loss_j: float = 0.0


def delivered_torque_nm(p: MotorParams, torque_req_nm: float, speed_rad_per_s: float, enabled: bool) -> float:
    """The requested torque within the envelope at a speed (0 when disabled)."""
    t_max = torque_max_nm(p, speed_rad_per_s) if enabled else 0.0
    return -t_max if torque_req_nm < -t_max else (t_max if torque_req_nm > t_max else torque_req_nm)


def step(p: MotorParams, s: MotorState, torque_nm: float, speed_rad_per_s: float, enabled: bool,
         dt_s: float) -> MotorState:
    """Book ``dt_s`` of a torque acting at a speed: DC power, loss and the energy integrals."""
    mech = torque_nm * speed_rad_per_s
    loss = loss_w(p, torque_nm, speed_rad_per_s) if enabled else 0.0
    dc = mech + loss
    return MotorState(speed_rad_per_s, torque_nm, dc,
                      s.mech_pos_j + (mech * dt_s if mech > 0.0 else 0.0),
                      s.mech_neg_j + (mech * dt_s if mech < 0.0 else 0.0),
                      s.dc_pos_j + (dc * dt_s if dc > 0.0 else 0.0),
                      s.dc_neg_j + (dc * dt_s if dc < 0.0 else 0.0),
                      s.loss_j + loss * dt_s)


class McuEcu:
    """MCU node: a traction machine geared to the wheels by ``ratio`` (machine speed = v·ratio/r).

    Delivers the requested torque within its envelope at the speed it receives; reports speed,
    torque, the DC power it draws (``MotorDcPower``, the BMS's load) and the torque available now
    both ways.

    Power is booked where the torque acts: on the bench a torque sent at tick k reaches the body
    ``acting_lag_ticks`` steps later (0 when MCU → TCM → VDS follow each other within one period,
    as the DBC's phases have them; one tick per hop that goes to an earlier phase), and the speeds of
    the latest body step the MCU knows are those of the step before the one it receives. So each
    tick books the torque of ``acting_lag_ticks + 1`` ticks ago at the mean speed of the latest
    known step, the DC power the bus really drew while that torque worked the body. Booked at the
    speed it was commanded at, the torque would do ≈ T·ω̇·(2.5 ticks) of work the body never saw
    (0.3 % of the UDDS energy). ``acting_lag_ticks`` None books at once (no body downstream).
    """

    node = "MCU"
    period_s = 0.01
    tx: ClassVar[Layout] = {"MCU_Status": ("MotorSpeed", "MotorTorque", "MotorDcPower"),
                            "MCU_Limits": ("MotorTorqueMaxPropel", "MotorTorqueMaxRegen")}
    rx: ClassVar[Layout] = {"HVSC_MotorCmd": ("MotorTorqueReq", "MotorEnable"), "VDS_Status": ("VehicleSpeed",)}

    def __init__(self, params: MotorParams, ratio: float, wheel_radius_m: float,
                 acting_lag_ticks: int | None = None) -> None:
        self.p = params
        self.rad_per_s_per_kph = ratio / wheel_radius_m / KPH_PER_M_PER_S
        #: a lost torque command (``ecus.supervision``): the torque ramps to zero, the enable holds
        self.command_reactions: dict[str, Reaction] = {
            "HVSC_MotorCmd": torque_ramp("MotorTorqueReq", params.torque_max_nm)}
        self.state = MotorState()
        self.torque_nm = 0.0
        self._pending = [0.0] * (0 if acting_lag_ticks is None else acting_lag_ticks + 1)
        self._omega_prev = 0.0
        self._out: Frames = {"MCU_Status": {}, "MCU_Limits": {}}

    def step(self, t_s: float, rx) -> dict:
        cmd = rx["HVSC_MotorCmd"]
        enabled = cmd["MotorEnable"] >= 1
        omega = rx["VDS_Status"]["VehicleSpeed"] * self.rad_per_s_per_kph
        torque = self.torque_nm = delivered_torque_nm(self.p, cmd["MotorTorqueReq"], omega, enabled)
        if self._pending:
            self._pending.append(torque)
            acting, omega_acting = self._pending.pop(0), 0.5 * (omega + self._omega_prev)
        else:
            acting, omega_acting = torque, omega
        self._omega_prev = omega
        s = self.state = step(self.p, self.state, acting, omega_acting, enabled, self.period_s)
        status, limits = self._out["MCU_Status"], self._out["MCU_Limits"]
        status["MotorSpeed"] = omega * RPM_PER_RAD_PER_S
        status["MotorTorque"] = torque
        status["MotorDcPower"] = s.dc_w / 1000.0
        limits["MotorTorqueMaxPropel"] = limits["MotorTorqueMaxRegen"] = torque_max_nm(self.p, omega)
        return self._out

    def snapshot(self) -> dict[str, float]:
        s = self.state
        return {"speed_rad_per_s": s.speed_rad_per_s, "torque_nm": s.torque_nm, "dc_w": s.dc_w,
                "mech_pos_j": s.mech_pos_j, "mech_neg_j": s.mech_neg_j, "dc_pos_j": s.dc_pos_j,
                "dc_neg_j": s.dc_neg_j, "loss_j": s.loss_j}
