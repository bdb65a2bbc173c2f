"""Driveline losses (transmission + final drive), MODELS.md §2 and §4, as pure functions.

Both forms act against the direction of power flow and never turn a small
input into an output of the other sign.
- ``power_loss``: P_loss = C0 + C1·|P_in| + C2·P_in² (kW), P_in = the engine-side power;
- ``torque_speed``: T_loss = C0 + C1·|T_in|/T_ref + C2·(s − s_ref)/s_ref (N·m, s in rpm, input side).
"""

from __future__ import annotations

from dataclasses import dataclass

from ecus.params import check_range
from ecus.units import RPM_PER_RAD_PER_S

MODELS = ("power_loss", "torque_speed")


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

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"model: expected one of {', '.join(MODELS)}, got {self.model!r}")
        for name in ("pl_c0_kw", "pl_c1", "pl_c2_per_kw", "ts_c0_nm", "ts_c1_nm", "ts_c2_nm"):
            check_range(name, getattr(self, name), lo=0.0)
        check_range("ts_t_ref_nm", self.ts_t_ref_nm, lo=0.0, lo_open=True)
        check_range("ts_s_ref_rpm", self.ts_s_ref_rpm, lo=0.0, lo_open=True)


def _toward_zero(value: float, loss: float) -> float:
    if value > 0.0:
        return max(value - loss, 0.0)
    if value < 0.0:
        return min(value + loss, 0.0)
    return 0.0


def output_torque_nm(p: DrivelineParams, torque_in_nm: float, speed_in_rad_per_s: float) -> float:
    """Torque left at the gearbox input side after the loss, for an input torque at an engine-side speed."""
    if p.model == "torque_speed":
        rpm = speed_in_rad_per_s * RPM_PER_RAD_PER_S
        loss = (p.ts_c0_nm + p.ts_c1_nm * abs(torque_in_nm) / p.ts_t_ref_nm
                + p.ts_c2_nm * (rpm - p.ts_s_ref_rpm) / p.ts_s_ref_rpm)
        return _toward_zero(torque_in_nm, max(loss, 0.0))
    power_kw = torque_in_nm * speed_in_rad_per_s / 1000.0
    if power_kw == 0.0:
        return 0.0
    loss_kw = p.pl_c0_kw + p.pl_c1 * abs(power_kw) + p.pl_c2_per_kw * power_kw * power_kw
    return torque_in_nm * _toward_zero(power_kw, loss_kw) / power_kw
