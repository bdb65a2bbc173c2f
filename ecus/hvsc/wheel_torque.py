"""HVSC for a single wheel actuator: pedals → torque request and friction brake.

APP × the propelling torque the MCU reports available now; BPP × the
maximum brake force. The glider's ideal actuator has no regeneration, so
braking is all friction.
"""

from __future__ import annotations

from typing import ClassVar

from ecus.frames import Frames, Layout
from ecus.hvsc.brakes import BrakeParams, max_brake_force_n, set_brake_command
from ecus.hvsc.monitor import READY


class WheelTorqueHvsc:
    node = "HVSC"
    period_s = 0.01
    tx: ClassVar[Layout] = {"HVSC_MotorCmd": ("MotorTorqueReq", "MotorEnable"),
                            "HVSC_BrakeCmd": ("FrictionBrakeReq", "BrakeLightReq"),
                            "HVSC_Status": ("HvscState", "DiagCode")}
    rx: ClassVar[Layout] = {"DRIVER_Pedals": ("AccelPedalPos", "BrakePedalPos"),
                            "MCU_Limits": ("MotorTorqueMaxPropel",)}

    def __init__(self, brakes: BrakeParams, mass_kg: float) -> None:
        self.brake_max_n = max_brake_force_n(brakes, mass_kg)
        self._out: Frames = {"HVSC_MotorCmd": {"MotorEnable": 1}, "HVSC_BrakeCmd": {},
                             "HVSC_Status": {"HvscState": READY, "DiagCode": 0}}

    def step(self, t_s: float, rx) -> dict:
        pedals = rx["DRIVER_Pedals"]
        self._out["HVSC_MotorCmd"]["MotorTorqueReq"] = (pedals["AccelPedalPos"] / 100.0
                                                        * rx["MCU_Limits"]["MotorTorqueMaxPropel"])
        set_brake_command(self._out["HVSC_BrakeCmd"], pedals["BrakePedalPos"], self.brake_max_n)
        return self._out
