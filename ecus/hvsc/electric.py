"""HVSC of a battery-electric car: pedals → motor torque and friction brake, within the limits on the bus.

Propelling: APP × the torque available now, the smaller of the MCU's
``MotorTorqueMaxPropel`` and the torque whose DC power fits the BMS's
``DischargePowerLimit`` less the DC/DC accessory load. Braking: the brake
pedal asks BPP × the maximum brake force (docs/models.md §7); the motor takes
``regen_fraction`` of it first, within ``MotorTorqueMaxRegen`` and the torque
whose returned power fits ``ChargePowerLimit`` plus the accessory load, and
the friction brakes take the rest. Regeneration fades out linearly from
``regen_full_kph`` to nothing at ``regen_cutoff_kph`` (where the machine's
losses would exceed what it recovers; friction holds the car at rest).

Power → torque uses the HVSC's copy of the machine's loss map (its
calibration, ``ecus.plant.motor``) at the speed the MCU reports. When the
battery allows no propulsion (discharge limit at or below the accessory
load: the bottom of the SOC window) the HVSC reports ``HvscState`` Degraded
with ``DiagCode`` ``DIAG_NO_PROPULSION_POWER``.

Input monitoring (``ecus.hvsc.monitor``, when a ``MonitorParams`` with
``enabled`` is given): timeouts and E2E errors of every input, the pedals'
0-100 % range and the SOC's 0-100 %, and the plausibility checks of
``plausibility``: ``MCU_Status.MotorTorque`` against the torque requested over
the last few steps (within the MCU's stated limits), a jump of
``BMS_Status.SOC``, and ``BMS_Limits`` against the pack's own draw. In
SafeState the HVSC requests no motor torque, propelling or regenerating: the
friction brakes take the whole brake demand.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ecus.frames import Frames, Layout
from ecus.hvsc.brakes import BrakeParams, max_brake_force_n, set_brake_command
from ecus.hvsc.genset_strategy import STRATEGIES, GensetControlParams
from ecus.hvsc.monitor import (DEGRADED, PEDAL_RANGE_PCT, PEDAL_RANGES, READY, SAFE_STATE, SOC_RANGES, Echo,
                               InputMonitor, MonitorParams, SocJump, limits_cover_draw)
from ecus.params import check_range
from ecus.plant.motor import MotorParams, torque_limits_for_dc_nm
from ecus.units import RPM_PER_RAD_PER_S

DIAG_NO_PROPULSION_POWER = 0x0101


@dataclass(frozen=True)
class ElectricHvscParams:
    """The HVSC section of an electrified car. Regenerative braking: share of the brake demand, and
    the low-speed cut-off with a fade band. A series hybrid adds its genset ``strategy``
    (``ecus.hvsc.genset_strategy.STRATEGIES``) and the strategy's ``genset`` parameters; the
    battery-electric car has neither."""

    regen_fraction: float = 0.85
    regen_cutoff_kph: float = 3.0   # no regeneration at or below this speed ...
    regen_full_kph: float = 8.0     # ... the full share above this one, linear in between
    strategy: str | None = None
    genset: GensetControlParams | None = None

    def __post_init__(self) -> None:
        check_range("regen_fraction", self.regen_fraction, lo=0.0, hi=1.0)
        check_range("regen_cutoff_kph", self.regen_cutoff_kph, lo=0.0)
        check_range("regen_full_kph", self.regen_full_kph, lo=self.regen_cutoff_kph)
        if self.strategy is not None and self.strategy not in STRATEGIES:
            raise ValueError(f"strategy: expected one of {', '.join(STRATEGIES)}, got {self.strategy!r}")
        if (self.strategy is None) != (self.genset is None):
            raise ValueError("genset: a genset strategy needs its genset section and the other way round")


def regen_share(p: ElectricHvscParams, speed_kph: float) -> float:
    """Share of the brake demand given to the motor at a speed (0 at or below the cut-off)."""
    if speed_kph <= p.regen_cutoff_kph:
        return 0.0
    if speed_kph >= p.regen_full_kph:
        return p.regen_fraction
    return p.regen_fraction * (speed_kph - p.regen_cutoff_kph) / (p.regen_full_kph - p.regen_cutoff_kph)


class ElectricHvsc:
    node = "HVSC"
    period_s = 0.01
    tx: ClassVar[Layout] = {"HVSC_MotorCmd": ("MotorTorqueReq", "MotorEnable"),
                            "HVSC_BrakeCmd": ("FrictionBrakeReq", "BrakeLightReq"),
                            "HVSC_Status": ("HvscState", "DiagCode")}
    rx: ClassVar[Layout] = {"DRIVER_Pedals": ("AccelPedalPos", "BrakePedalPos"),
                            "MCU_Limits": ("MotorTorqueMaxPropel", "MotorTorqueMaxRegen"),
                            "MCU_Status": ("MotorSpeed", "MotorTorque"),
                            "BMS_Limits": ("DischargePowerLimit", "ChargePowerLimit"),
                            "BMS_Status": ("SOC", "PackVoltage", "PackCurrent"),
                            "VDS_Status": ("VehicleSpeed",)}

    def __init__(self, params: ElectricHvscParams, brakes: BrakeParams, mass_kg: float, motor: MotorParams,
                 ratio: float, wheel_radius_m: float, accessory_w: float,
                 monitor: MonitorParams | None = None) -> None:
        self.p = params
        self.mp = monitor or MonitorParams()
        self.monitor = (InputMonitor(monitor, self.rx, {**PEDAL_RANGES, **SOC_RANGES})
                        if monitor and monitor.enabled else None)
        self.motor_requests = Echo()
        rate = self.mp.soc_rate_max_pct_per_s
        self.soc_jump = SocJump(rate) if rate is not None else None  # None: no pack stated, no check
        self.bms_limits_before: dict | None = None  # the BMS's previous limits report
        self.motor = motor
        self.brake_max_n = max_brake_force_n(brakes, mass_kg)
        self.n_per_nm = ratio / wheel_radius_m  # wheel force per motor torque
        self.accessory_w = accessory_w
        self.torque_limits_nm = (0.0, 0.0)
        self._out: Frames = {"HVSC_MotorCmd": {"MotorEnable": 1}, "HVSC_BrakeCmd": {},
                             "HVSC_Status": {"HvscState": READY, "DiagCode": 0}}

    def attach_rx_status(self, status) -> None:
        if self.monitor is not None:
            self.monitor.attach(status)

    def plausibility(self, t_s: float, rx) -> dict[str, bool]:
        """The HVSC's own checks of its inputs, by message, each only on a fresh frame of it (a stale
        frame is the timeout's business): the motor torque the MCU reports is one of the last
        requests within the MCU's limits; the SOC does not jump; the pack's draw is within the BMS's
        limits."""
        m, mp, checks = self.monitor, self.mp, {}
        assert m is not None
        if m.fresh("MCU_Status", t_s):
            lim = rx["MCU_Limits"]
            checks["MCU_Status"] = self.motor_requests.plausible(
                rx["MCU_Status"]["MotorTorque"], mp.torque_tol_nm, mp.torque_tol_fraction,
                -lim["MotorTorqueMaxRegen"], lim["MotorTorqueMaxPropel"])
        if self.soc_jump is not None and m.fresh("BMS_Status", t_s):
            checks["BMS_Status"] = self.soc_jump.plausible(t_s, rx["BMS_Status"]["SOC"])
        if m.fresh("BMS_Limits", t_s):
            limits = rx["BMS_Limits"]
            checks["BMS_Limits"] = limits_cover_draw(mp, rx["BMS_Status"], limits, self.bms_limits_before,
                                                     self.own_charge_kw())
            self.bms_limits_before = dict(limits)
        return checks

    def own_charge_kw(self) -> float:
        """Charge into the pack this HVSC commanded besides regeneration (kW; none in a battery car)."""
        return 0.0

    def check_inputs(self, t_s: float, rx) -> int:
        """The monitor's state after this step's checks (Ready without monitoring)."""
        return READY if self.monitor is None else self.monitor.check(t_s, rx, self.plausibility(t_s, rx))

    def dc_window_w(self, rx) -> tuple[float, float]:
        """``(draw, return)``: DC power the motor may draw from, or return to, the bus now: the BMS's
        limits less (plus) the DC/DC accessory load."""
        bms = rx["BMS_Limits"]
        return (1000.0 * bms["DischargePowerLimit"] - self.accessory_w,
                1000.0 * bms["ChargePowerLimit"] + self.accessory_w)

    def limits_nm(self, rx) -> tuple[float, float]:
        """``(propel, regen)`` motor torque allowed now by the MCU's and the BMS's frames."""
        mcu = rx["MCU_Limits"]
        omega = rx["MCU_Status"]["MotorSpeed"] / RPM_PER_RAD_PER_S
        propel, regen = torque_limits_for_dc_nm(self.motor, omega, *self.dc_window_w(rx))
        return min(propel, mcu["MotorTorqueMaxPropel"]), min(regen, mcu["MotorTorqueMaxRegen"])

    def step(self, t_s: float, rx) -> dict:
        pedals = rx["DRIVER_Pedals"]
        state = self.check_inputs(t_s, rx)
        propel, regen = self.torque_limits_nm = self.limits_nm(rx) if state != SAFE_STATE else (0.0, 0.0)
        lo, hi = PEDAL_RANGE_PCT
        app, bpp = (min(max(x, lo), hi) for x in (pedals["AccelPedalPos"], pedals["BrakePedalPos"]))
        demand_n = bpp / 100.0 * self.brake_max_n
        regen_nm = min(regen, regen_share(self.p, rx["VDS_Status"]["VehicleSpeed"]) * demand_n / self.n_per_nm)
        self._out["HVSC_MotorCmd"]["MotorTorqueReq"] = app / 100.0 * propel - regen_nm
        self.motor_requests.push(self._out["HVSC_MotorCmd"]["MotorTorqueReq"])
        brake = self._out["HVSC_BrakeCmd"]
        set_brake_command(brake, bpp, self.brake_max_n)
        brake["FrictionBrakeReq"] = max(0.0, demand_n - regen_nm * self.n_per_nm)
        status = self._out["HVSC_Status"]
        if state != READY:
            assert self.monitor is not None
            status["HvscState"], status["DiagCode"] = state, self.monitor.diag_code
        elif self.dc_window_w(rx)[0] <= 0.0:
            status["HvscState"], status["DiagCode"] = DEGRADED, DIAG_NO_PROPULSION_POWER
        else:
            status["HvscState"], status["DiagCode"] = READY, 0
        return self._out

    def snapshot(self) -> dict[str, float]:
        return {"torque_max_propel_nm": self.torque_limits_nm[0], "torque_max_regen_nm": self.torque_limits_nm[1],
                "torque_req_nm": self._out["HVSC_MotorCmd"]["MotorTorqueReq"],
                "friction_req_n": self._out["HVSC_BrakeCmd"]["FrictionBrakeReq"]}
