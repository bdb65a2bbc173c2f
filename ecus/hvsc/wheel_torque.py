"""HVSC for a single wheel actuator: pedals → torque request and friction brake.

APP × the propelling torque the MCU reports available now; BPP × the
maximum brake force (``max_decel_g`` at test mass, MODELS.md §7). The
glider's ideal actuator has no regeneration, so braking is all friction.
"""

from __future__ import annotations

from dataclasses import dataclass

from ecus.params import check_range
from ecus.units import G_M_PER_S2

READY = 1


@dataclass(frozen=True)
class BrakeParams:
    """Friction brakes: the force at full brake pedal is ``max_decel_g`` × g × test mass."""

    max_decel_g: float = 0.9

    def __post_init__(self) -> None:
        check_range("max_decel_g", self.max_decel_g, lo=0.0, hi=2.0, lo_open=True)


class WheelTorqueHvsc:
    node = "HVSC"
    period_s = 0.01
    tx = {"HVSC_MotorCmd": ("MotorTorqueReq", "MotorEnable"),
          "HVSC_BrakeCmd": ("FrictionBrakeReq", "BrakeLightReq"),
          "HVSC_Status": ("HvscState", "DiagCode")}
    rx = {"DRIVER_Pedals": ("AccelPedalPos", "BrakePedalPos"),
          "MCU_Limits": ("MotorTorqueMaxPropel",)}

    def __init__(self, brakes: BrakeParams, mass_kg: float) -> None:
        self.brake_max_n = brakes.max_decel_g * G_M_PER_S2 * mass_kg
        self._out = {"HVSC_MotorCmd": {"MotorEnable": 1}, "HVSC_BrakeCmd": {},
                     "HVSC_Status": {"HvscState": READY, "DiagCode": 0}}

    def step(self, t_s: float, rx) -> dict:
        pedals = rx["DRIVER_Pedals"]
        app, bpp = pedals["AccelPedalPos"], pedals["BrakePedalPos"]
        self._out["HVSC_MotorCmd"]["MotorTorqueReq"] = app / 100.0 * rx["MCU_Limits"]["MotorTorqueMaxPropel"]
        brake = self._out["HVSC_BrakeCmd"]
        brake["FrictionBrakeReq"] = bpp / 100.0 * self.brake_max_n
        brake["BrakeLightReq"] = 1 if bpp > 0.0 else 0
        return self._out
