"""HVSC of a conventional car: accelerator → engine torque within what the ECM reports, brake → friction.

It sees the plant only through frames: ``ECM_Limits.EngineTorqueMax`` is the
torque the engine can deliver now (WOT at its speed, accessory load taken).
Where the vehicle states its tyres' adhesion (``TractionLimit``), what the
powertrain can deliver is also what the tyres transmit: the HVSC reads the
gear and the launch device's slip (``TCM_Status``, ``ECM_Status.EngineSpeed``)
and the pedal scales the smaller of the two (docs/models.md §7: APP × the torque
the powertrain can deliver now). No fuel cut: the engine stays on and idles
when no torque is asked.

Input monitoring (``ecus.hvsc.monitor``, on unless the vehicle file says
``monitor.enabled: false``): timeouts and E2E errors of every input, the
pedals' 0-100 % range, and the plausibility of ``ECM_Status.EngineTorque``
against the torque requested over the last few steps. In SafeState the HVSC
requests no engine torque (the engine idles), the friction brakes follow the
brake pedal. The brake-override rule holds with or without the monitoring:
brake and accelerator pressed together → no torque request (Degraded,
``DIAG_BRAKE_OVERRIDE``) until the brake is released.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ecus.frames import Frames, Layout
from ecus.hvsc.brakes import BrakeParams, max_brake_force_n, set_brake_command
from ecus.plant.gearbox import GearboxParams, launch_multiplication, overall_ratio
from ecus.units import RPM_PER_RAD_PER_S
from ecus.hvsc.monitor import (DEGRADED, DIAG_BRAKE_OVERRIDE, PEDAL_RANGE_PCT, PEDAL_RANGES, READY, SAFE_STATE,
                               InputMonitor, MonitorParams)

#: requests kept for the torque plausibility check (the ECM answers two steps later; margin for real time)
REQUEST_HISTORY = 4


@dataclass(frozen=True)
class TractionLimit:
    """The tyres' limit at the wheels (N·m) and the gearbox that reaches them."""

    gearbox: GearboxParams
    wheel_torque_max_nm: float

    def engine_torque_nm(self, gear: int, engine_rpm: float, input_rpm: float) -> float:
        """The engine torque (N·m) that brings the wheels to the limit in ``gear``, through the slipping
        launch device."""
        k = launch_multiplication(self.gearbox, engine_rpm / RPM_PER_RAD_PER_S, input_rpm / RPM_PER_RAD_PER_S)
        return self.wheel_torque_max_nm / (overall_ratio(self.gearbox, gear) * k)


class ConventionalHvsc:
    node = "HVSC"
    period_s = 0.01
    tx: ClassVar[Layout] = {"HVSC_EngineCmd": ("EngineTorqueReq", "EngineSpeedReq", "EngineOnReq"),
                            "HVSC_BrakeCmd": ("FrictionBrakeReq", "BrakeLightReq"),
                            "HVSC_Status": ("HvscState", "DiagCode")}
    rx = {"DRIVER_Pedals": ("AccelPedalPos", "BrakePedalPos"),
          "ECM_Limits": ("EngineTorqueMax",),
          "ECM_Status": ("EngineTorque",)}

    def __init__(self, brakes: BrakeParams, mass_kg: float, monitor: MonitorParams | None = None,
                 traction: TractionLimit | None = None) -> None:
        self.brake_max_n = max_brake_force_n(brakes, mass_kg)
        self.traction = traction
        if traction is not None:
            self.rx = {**self.rx, "ECM_Status": ("EngineTorque", "EngineSpeed"),
                       "TCM_Status": ("GearActual", "InputSpeed")}
        self.mp = monitor or MonitorParams()
        self.monitor = InputMonitor(self.mp, self.rx, PEDAL_RANGES) if self.mp.enabled else None
        self._requests = [0.0] * REQUEST_HISTORY
        self._override = False
        self._out: Frames = {"HVSC_EngineCmd": {"EngineOnReq": 1, "EngineSpeedReq": 0}, "HVSC_BrakeCmd": {},
                             "HVSC_Status": {"HvscState": READY, "DiagCode": 0}}

    def attach_rx_status(self, status) -> None:
        if self.monitor is not None:
            self.monitor.attach(status)

    def torque_plausible(self, t_s: float, rx) -> bool:
        """``ECM_Status.EngineTorque`` is what the ECM makes of one of the last requests (within its
        limit), give or take the tolerance. A stale frame is the timeout's business, not this check's."""
        assert self.monitor is not None
        if not self.monitor.fresh("ECM_Status", t_s):
            return True
        t_max, requests = rx["ECM_Limits"]["EngineTorqueMax"], self._requests
        # the requests clamped to [0, t_max]; clamping is monotone, so the extremes are the extremes clamped
        lo, hi = min(max(min(requests), 0.0), t_max), min(max(max(requests), 0.0), t_max)
        tol = self.mp.torque_tol_nm + self.mp.torque_tol_fraction * hi
        return lo - tol <= rx["ECM_Status"]["EngineTorque"] <= hi + tol

    def step(self, t_s: float, rx) -> dict:
        pedals = rx["DRIVER_Pedals"]
        app, bpp = pedals["AccelPedalPos"], pedals["BrakePedalPos"]
        cmd, status = self._out["HVSC_EngineCmd"], self._out["HVSC_Status"]
        available = rx["ECM_Limits"]["EngineTorqueMax"]
        if self.traction is not None:
            tcm = rx["TCM_Status"]
            gear = min(max(int(tcm["GearActual"]), 1), len(self.traction.gearbox.ratios))
            available = min(available, self.traction.engine_torque_nm(gear, rx["ECM_Status"]["EngineSpeed"],
                                                                       tcm["InputSpeed"]))
        torque = app / 100.0 * available
        state, diag = READY, 0
        if self.monitor is not None:
            state = self.monitor.check(t_s, rx, {"ECM_Status": self.torque_plausible(t_s, rx)})
            diag = self.monitor.diag_code
        threshold = self.mp.brake_override_pct
        self._override = bpp > threshold and (self._override or app > threshold)
        if state == SAFE_STATE or self._override:
            torque = 0.0
        if self._override and state == READY:
            state, diag = DEGRADED, DIAG_BRAKE_OVERRIDE
        cmd["EngineTorqueReq"] = torque
        self._requests.pop(0)
        self._requests.append(torque)
        status["HvscState"], status["DiagCode"] = state, diag
        lo, hi = PEDAL_RANGE_PCT
        set_brake_command(self._out["HVSC_BrakeCmd"], min(max(bpp, lo), hi), self.brake_max_n)
        return self._out
