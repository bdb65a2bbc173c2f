"""PID cycle follower (docs/models.md §7) as the DRIVER ECU.

Error ``e = v_cycle(t) − v`` (m/s) → pedal command ``u ∈ [−100, 100] %``:
positive is the accelerator (APP), negative the brake (BPP). A feed-forward
term on the cycle's acceleration over the next ``preview_s`` and a clamped,
conditionally-integrated integral (anti-windup) are allowed by the spec.
While the cycle stands still the driver holds the brake at
``standstill_brake_pct`` and clears the integral, as a driver does at a stop
(otherwise a wound-up integral creeps the car against the brake).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ecus.frames import Frames, Layout
from ecus.params import check_range

from ecus.units import KPH_PER_M_PER_S


@dataclass(frozen=True)
class DriverParams:
    """Gains per m/s of speed error; feed-forward in % pedal per m/s² of cycle acceleration."""

    kp: float = 250.0
    ki: float = 10.0
    kd: float = 0.05
    feedforward_pct_per_m_per_s2: float = 0.0
    preview_s: float = 0.0
    standstill_brake_pct: float = 20.0

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd", "feedforward_pct_per_m_per_s2", "preview_s"):
            check_range(name, getattr(self, name), lo=0.0)
        check_range("standstill_brake_pct", self.standstill_brake_pct, lo=0.0, hi=100.0)


@dataclass
class PidState:
    integral: float = 0.0
    last_error: float = 0.0


def pid_step(p: DriverParams, s: PidState, error: float, feedforward: float, dt_s: float) -> tuple[float, PidState]:
    """One PID update; returns the pedal command (%, saturated) and the new state."""
    derivative = (error - s.last_error) / dt_s
    integral = s.integral + p.ki * error * dt_s
    integral = max(-100.0, min(100.0, integral))
    u = p.kp * error + integral + p.kd * derivative + feedforward
    if (u > 100.0 and error > 0) or (u < -100.0 and error < 0):
        integral = s.integral  # anti-windup: do not integrate further into saturation
        u = p.kp * error + integral + p.kd * derivative + feedforward
    return max(-100.0, min(100.0, u)), PidState(integral, error)


class CycleFollower:
    """DRIVER node: reads VDS_Status.VehicleSpeed, sends DRIVER_Pedals every 10 ms."""

    node = "DRIVER"
    period_s = 0.01
    tx: ClassVar[Layout] = {"DRIVER_Pedals": ("AccelPedalPos", "BrakePedalPos", "PedalValid"),
                            "DRIVER_Status": ("TargetSpeed", "SpeedError")}
    rx: ClassVar[Layout] = {"VDS_Status": ("VehicleSpeed",)}

    def __init__(self, params: DriverParams, cycle) -> None:
        self.p = params
        self._t = [float(x) for x in cycle.time_s]  # lists: scalar access in the loop
        self._v = [float(x) for x in cycle.speed_m_per_s]
        self._i = 0
        self.state = PidState()
        self.target_m_per_s = 0.0
        self.pedal_pct = 0.0
        self._out: Frames = {"DRIVER_Pedals": {"PedalValid": 1}, "DRIVER_Status": {}}

    def cycle_speed(self, t_s: float) -> float:
        """Cycle speed (m/s) at ``t_s``, linear between samples; a cursor keeps it O(1)."""
        t, v = self._t, self._v
        i = self._i
        n = len(t) - 1
        while i < n - 1 and t[i + 1] <= t_s:
            i += 1
        self._i = i
        if t_s >= t[n]:
            return v[n]
        t0, t1 = t[i], t[i + 1]
        return v[i] + (v[i + 1] - v[i]) * (t_s - t0) / (t1 - t0)

    def _at_stop(self) -> bool:
        """The cycle is at rest at both ends of the current interval."""
        i = self._i
        return self._v[i] == 0.0 and self._v[min(i + 1, len(self._v) - 1)] == 0.0

    def _preview_accel(self, t_s: float, v_now: float) -> float:
        if self.p.preview_s <= 0.0:
            return 0.0
        t_ahead = min(t_s + self.p.preview_s, self._t[-1])
        i_keep = self._i
        v_ahead = self.cycle_speed(t_ahead)
        self._i = i_keep
        return (v_ahead - v_now) / self.p.preview_s

    def step(self, t_s: float, rx) -> dict:
        v = rx["VDS_Status"]["VehicleSpeed"] / KPH_PER_M_PER_S
        target = self.target_m_per_s = self.cycle_speed(t_s)
        if target == 0.0 and self._at_stop():
            u, self.state = -self.p.standstill_brake_pct, PidState()
        else:
            ff = self.p.feedforward_pct_per_m_per_s2 * self._preview_accel(t_s, target)
            u, self.state = pid_step(self.p, self.state, target - v, ff, self.period_s)
        self.pedal_pct = u
        pedals, status = self._out["DRIVER_Pedals"], self._out["DRIVER_Status"]
        pedals["AccelPedalPos"] = u if u > 0.0 else 0.0
        pedals["BrakePedalPos"] = -u if u < 0.0 else 0.0
        status["TargetSpeed"] = target * KPH_PER_M_PER_S
        status["SpeedError"] = (target - v) * KPH_PER_M_PER_S
        return self._out

    def snapshot(self) -> dict[str, float]:
        return {"cycle_speed_m_per_s": self.target_m_per_s, "pedal_pct": self.pedal_pct}
