"""The parallel hybrids' transmissions on one TCM: engine + six-speed, and the electric machine's path.

Two layouts (docs/vehicles.md, Parallel):
- through the road (PTTR): the engine and its six-speed drive the front axle, the traction machine
  and its single-speed reducer (7.05:1) the rear axle. ``TwoAxleTcm`` runs the gearbox
  (``ecus.plant.gearbox.GearboxEcu``) and the reducer (``ecus.plant.reducer.ReducerEcu``) side by
  side; ``TCM_Status.OutputTorque`` is the sum of both axles' wheel torques, ``InputSpeed`` and
  ``GearActual`` are the gearbox's. Driveline loss = both paths' input less output energy.
- belted (BAS): the machine is belted to the crankshaft (``belt_ratio`` machine turns per engine
  turn) and its torque joins the engine's at the gearbox input. ``BeltedGearboxEcu`` is the gearbox
  with that second input; the machine turns only with the engine (``BeltMcuEcu``): when the engine
  is off the launch device is open and the belt stands still.
"""

from __future__ import annotations

from typing import ClassVar

from ecus.frames import Frames, Layout
from ecus.plant.gearbox import GearboxEcu, GearboxParams
from ecus.plant.motor import McuEcu, MotorParams, delivered_torque_nm, step, torque_max_nm
from ecus.plant.reducer import ReducerEcu, ReducerParams
from ecus.units import RPM_PER_RAD_PER_S

class TwoAxleTcm:
    """TCM node of a through-the-road hybrid: front six-speed + rear single speed."""

    node = "TCM"
    period_s = 0.01
    tx: ClassVar[Layout] = {"TCM_Status": ("GearActual", "ShiftInProgress", "OutputTorque", "InputSpeed")}

    def __init__(self, gearbox: GearboxParams, reducer: ReducerParams, machine_torque_max_nm: float,
                 wheel_radius_m: float, idle_rad_per_s: float, redline_rad_per_s: float, cycle_name: str) -> None:
        self.front = GearboxEcu(gearbox, wheel_radius_m, idle_rad_per_s, redline_rad_per_s, cycle_name)
        self.rear = ReducerEcu(reducer, machine_torque_max_nm, wheel_radius_m)
        self.rx: Layout = {}
        for part in (self.front, self.rear):
            for msg, sigs in part.rx.items():
                self.rx[msg] = tuple(dict.fromkeys((*self.rx.get(msg, ()), *sigs)))
        self._out: Frames = {"TCM_Status": {"ShiftInProgress": 0}}

    def step(self, t_s: float, rx) -> dict:
        front = self.front.step(t_s, rx)["TCM_Status"]
        rear = self.rear.step(t_s, rx)["TCM_Status"]
        out = self._out["TCM_Status"]
        out["GearActual"] = front["GearActual"]
        out["InputSpeed"] = front["InputSpeed"]
        out["OutputTorque"] = front["OutputTorque"] + rear["OutputTorque"]
        return self._out

    def snapshot(self) -> dict[str, float]:
        f, r = self.front.state, self.rear.state
        return {"gear": f.gear, "input_j": f.input_j + r.input_j, "output_j": f.output_j + r.output_j,
                "front_output_j": f.output_j, "rear_output_j": r.output_j}


class BeltedGearboxEcu(GearboxEcu):
    """The six-speed with the belted machine's torque (× ``belt_ratio``) added to the engine's at its input."""

    rx: ClassVar[Layout] = {**GearboxEcu.rx, "MCU_Status": ("MotorTorque",)}

    def __init__(self, params: GearboxParams, wheel_radius_m: float, idle_rad_per_s: float,
                 redline_rad_per_s: float, cycle_name: str, belt_ratio: float) -> None:
        super().__init__(params, wheel_radius_m, idle_rad_per_s, redline_rad_per_s, cycle_name)
        self.belt_ratio = belt_ratio

    def input_torque_nm(self, rx, engine_rad_per_s: float) -> float:
        """The engine's torque plus ``belt_ratio`` × the machine's while the engine turns (N·m)."""
        t_e = rx["ECM_Status"]["EngineTorque"]
        return t_e + (self.belt_ratio * rx["MCU_Status"]["MotorTorque"] if engine_rad_per_s > 0.0 else 0.0)


class BeltMcuEcu(McuEcu):
    """MCU of a machine belted to the engine: it turns at ``belt_ratio`` × the engine speed the ECM
    reports, and can give or take torque only while the engine turns (its limits are 0 otherwise)."""

    rx: ClassVar[Layout] = {"HVSC_MotorCmd": ("MotorTorqueReq", "MotorEnable"), "ECM_Status": ("EngineSpeed",)}

    def __init__(self, params: MotorParams, belt_ratio: float) -> None:
        super().__init__(params, 1.0, 1.0, acting_lag_ticks=None)
        self.belt_ratio = belt_ratio

    def step(self, t_s: float, rx) -> dict:
        cmd = rx["HVSC_MotorCmd"]
        omega = rx["ECM_Status"]["EngineSpeed"] / RPM_PER_RAD_PER_S * self.belt_ratio
        turning = omega > 0.0
        enabled = cmd["MotorEnable"] >= 1 and turning
        torque = self.torque_nm = delivered_torque_nm(self.p, cmd["MotorTorqueReq"], omega, enabled)
        s = self.state = step(self.p, self.state, torque, omega, enabled, self.period_s)
        status, limits = self._out["MCU_Status"], self._out["MCU_Limits"]
        status["MotorSpeed"] = omega * RPM_PER_RAD_PER_S
        status["MotorTorque"] = torque
        status["MotorDcPower"] = s.dc_w / 1000.0
        t_max = torque_max_nm(self.p, omega) if turning else 0.0
        limits["MotorTorqueMaxPropel"] = limits["MotorTorqueMaxRegen"] = t_max
        return self._out
