"""HVSC of a conventional car: accelerator → engine torque within what the ECM reports, brake → friction.

It sees the plant only through frames: ``ECM_Limits.EngineTorqueMax`` is the
torque the engine can deliver now (WOT at its speed, accessory load taken).
No fuel cut: the engine stays on and idles when no torque is asked.
"""

from __future__ import annotations

from ecus.hvsc.brakes import BrakeParams, max_brake_force_n, set_brake_command
from ecus.hvsc.wheel_torque import READY


class ConventionalHvsc:
    node = "HVSC"
    period_s = 0.01
    tx = {"HVSC_EngineCmd": ("EngineTorqueReq", "EngineSpeedReq", "EngineOnReq"),
          "HVSC_BrakeCmd": ("FrictionBrakeReq", "BrakeLightReq"),
          "HVSC_Status": ("HvscState", "DiagCode")}
    rx = {"DRIVER_Pedals": ("AccelPedalPos", "BrakePedalPos"),
          "ECM_Limits": ("EngineTorqueMax",)}

    def __init__(self, brakes: BrakeParams, mass_kg: float) -> None:
        self.brake_max_n = max_brake_force_n(brakes, mass_kg)
        self._out = {"HVSC_EngineCmd": {"EngineOnReq": 1, "EngineSpeedReq": 0}, "HVSC_BrakeCmd": {},
                     "HVSC_Status": {"HvscState": READY, "DiagCode": 0}}

    def step(self, t_s: float, rx) -> dict:
        pedals = rx["DRIVER_Pedals"]
        self._out["HVSC_EngineCmd"]["EngineTorqueReq"] = (pedals["AccelPedalPos"] / 100.0
                                                          * rx["ECM_Limits"]["EngineTorqueMax"])
        set_brake_command(self._out["HVSC_BrakeCmd"], pedals["BrakePedalPos"], self.brake_max_n)
        return self._out
