"""Driveline losses (transmission + final drive), docs/models.md §2 and §4, as pure functions.

Both forms act against the direction of power flow and never turn a small
torque into one of the other sign (a gearbox carrying no torque coasts).
- ``power_loss``: P_loss = C0 + C1·|P_in| + C2·P_in² (kW), P_in = the engine-side power;
- ``torque_speed``: T_loss = C0 + C1·|T|/T_ref + C2·(s − s_ref)/s_ref (N·m, s in rpm), with T and s
  taken at the side ``ts_loss_side`` names. The study (its Eq. 3-17) does not say which side;
  ``output`` (the default, docs/models.md §4 rev.): T = the wheel torque, s = the wheel speed, the loss
  subtracted at the wheels, which loses 7–8 % of the shaft energy on the cycles as the study's own rows
  imply; ``input``: T, s and the loss at the engine side (about 16–28 %), kept to report that reading.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ecus.params import check_range
from ecus.units import RPM_PER_RAD_PER_S

MODELS = ("power_loss", "torque_speed")
LOSS_SIDES = ("output", "input")


@dataclass(frozen=True)
class DrivelineParams:
    model: str
    pl_c0_kw: float = 0.6
    pl_c1: float = 0.007
    pl_c2_per_kw: float = 0.00037
    ts_c0_nm: float = 8.0
    ts_c1_nm: float = 10.0
    ts_c2_nm: float = 4.0
    ts_t_ref_nm: float = 200.0
    ts_s_ref_rpm: float = 2000.0
    ts_loss_side: str = "output"

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"model: expected one of {', '.join(MODELS)}, got {self.model!r}")
        if self.ts_loss_side not in LOSS_SIDES:
            raise ValueError(f"ts_loss_side: expected one of {', '.join(LOSS_SIDES)}, got {self.ts_loss_side!r}")
        for name in ("pl_c0_kw", "pl_c1", "pl_c2_per_kw", "ts_c0_nm", "ts_c1_nm", "ts_c2_nm"):
            check_range(name, getattr(self, name), lo=0.0)
        check_range("ts_t_ref_nm", self.ts_t_ref_nm, lo=self.ts_c1_nm, lo_open=True)  # keeps C1/T_ref < 1
        check_range("ts_s_ref_rpm", self.ts_s_ref_rpm, lo=0.0, lo_open=True)


def _toward_zero(value: float, loss: float) -> float:
    if value > 0.0:
        return max(value - loss, 0.0)
    if value < 0.0:
        return min(value + loss, 0.0)
    return 0.0


def _torque_speed_out(p: DrivelineParams, gross_nm: float, rpm: float) -> float:
    """Torque after an Eq. 3-17 loss that depends on the torque it leaves (|T|): T = gross ∓ loss(T),
    solved in closed form; propelling it stops at zero, braking the wheels supply the loss."""
    a = p.ts_c0_nm + p.ts_c2_nm * (rpm - p.ts_s_ref_rpm) / p.ts_s_ref_rpm
    b = p.ts_c1_nm / p.ts_t_ref_nm
    if gross_nm > 0.0:
        t = (gross_nm - a) / (1.0 + b)
        return gross_nm if a + b * t < 0.0 else max(t, 0.0)
    if gross_nm < 0.0:
        t = (gross_nm - a) / (1.0 - b)
        return gross_nm if a - b * t < 0.0 else t
    return 0.0


def _torque_speed_in(p: DrivelineParams, torque_in_nm: float, rpm_in: float) -> float:
    loss = (p.ts_c0_nm + p.ts_c1_nm * abs(torque_in_nm) / p.ts_t_ref_nm
            + p.ts_c2_nm * (rpm_in - p.ts_s_ref_rpm) / p.ts_s_ref_rpm)
    return _toward_zero(torque_in_nm, max(loss, 0.0))


def output_torque_nm(p: DrivelineParams, torque_in_nm: float, speed_in_rad_per_s: float, ratio: float) -> float:
    """Torque at the output (wheel) side, N·m, for an input torque (N·m) at the input speed (rad/s)
    through the overall ratio ``ratio``, after the driveline's loss."""
    if p.model == "torque_speed":
        rpm_in = speed_in_rad_per_s * RPM_PER_RAD_PER_S
        if p.ts_loss_side == "input":
            return _torque_speed_in(p, torque_in_nm, rpm_in) * ratio
        return _torque_speed_out(p, torque_in_nm * ratio, rpm_in / ratio)
    power_kw = torque_in_nm * speed_in_rad_per_s / 1000.0
    if power_kw == 0.0:
        return 0.0
    loss_kw = p.pl_c0_kw + p.pl_c1 * abs(power_kw) + p.pl_c2_per_kw * power_kw * power_kw
    return torque_in_nm * ratio * _toward_zero(power_kw, loss_kw) / power_kw


def output_torques_nm(p: DrivelineParams, torques_in_nm: Sequence[float], speed_in_rad_per_s: float,
                      ratio: float) -> list[float]:
    """``output_torque_nm`` (N·m at the output) of many input torques (N·m) at one input speed (rad/s),
    the speed terms worked out once: element by element the same arithmetic, the same floats."""
    if p.model != "torque_speed" or p.ts_loss_side == "input":
        return [output_torque_nm(p, t, speed_in_rad_per_s, ratio) for t in torques_in_nm]
    rpm = speed_in_rad_per_s * RPM_PER_RAD_PER_S / ratio
    a = p.ts_c0_nm + p.ts_c2_nm * (rpm - p.ts_s_ref_rpm) / p.ts_s_ref_rpm
    b = p.ts_c1_nm / p.ts_t_ref_nm
    out = []
    for t_in in torques_in_nm:
        gross = t_in * ratio
        if gross > 0.0:
            t = (gross - a) / (1.0 + b)
            out.append(gross if a + b * t < 0.0 else max(t, 0.0))
        elif gross < 0.0:
            t = (gross - a) / (1.0 - b)
            out.append(gross if a - b * t < 0.0 else t)
        else:
            out.append(0.0)
    return out
