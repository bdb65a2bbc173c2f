"""An ideal wheel actuator on the MCU node: lossless, delivers the torque requested.

Used by the glider to prove the bench: tractive force as requested up to
``max_force_n``, no losses, DC power = mechanical power.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ecus.frames import Frames, Layout
from ecus.params import check_range
from ecus.supervision import Reaction, torque_ramp
from ecus.units import KPH_PER_M_PER_S, RPM_PER_RAD_PER_S

@dataclass(frozen=True)
class IdealDriveParams:
    """Wheel-hub actuator (ratio 1): torque limit = ``max_force_n`` × wheel radius."""

    max_force_n: float

    def __post_init__(self) -> None:
        check_range("max_force_n", self.max_force_n, lo=0.0, lo_open=True)

class IdealDriveEcu:
    node = "MCU"
    period_s = 0.01
    tx: ClassVar[Layout] = {"MCU_Status": ("MotorSpeed", "MotorTorque", "MotorDcPower"),
                            "MCU_Limits": ("MotorTorqueMaxPropel", "MotorTorqueMaxRegen")}
    rx: ClassVar[Layout] = {"HVSC_MotorCmd": ("MotorTorqueReq", "MotorEnable"), "VDS_Status": ("VehicleSpeed",)}

    def __init__(self, params: IdealDriveParams, wheel_radius_m: float) -> None:
        self.r = wheel_radius_m
        self.torque_max_nm = params.max_force_n * wheel_radius_m
        #: a lost torque command (``ecus.supervision``): the torque ramps to zero, the enable holds
        self.command_reactions: dict[str, Reaction] = {
            "HVSC_MotorCmd": torque_ramp("MotorTorqueReq", self.torque_max_nm)}
        self.torque_nm = 0.0
        self._out: Frames = {"MCU_Status": {}, "MCU_Limits": {"MotorTorqueMaxPropel": self.torque_max_nm,
                             "MotorTorqueMaxRegen": self.torque_max_nm}}

    def step(self, t_s: float, rx) -> dict:
        cmd = rx["HVSC_MotorCmd"]
        t_max = self.torque_max_nm
        req = cmd["MotorTorqueReq"] if cmd["MotorEnable"] else 0.0
        self.torque_nm = -t_max if req < -t_max else (t_max if req > t_max else req)
        omega = rx["VDS_Status"]["VehicleSpeed"] / KPH_PER_M_PER_S / self.r
        status = self._out["MCU_Status"]
        status["MotorSpeed"] = omega * RPM_PER_RAD_PER_S
        status["MotorTorque"] = self.torque_nm
        status["MotorDcPower"] = self.torque_nm * omega / 1000.0
        return self._out
