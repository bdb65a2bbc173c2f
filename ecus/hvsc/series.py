"""HVSC of a series hybrid: the electric car's traction control plus the genset (docs/models.md §11).

Traction is ``ElectricHvsc``'s (pedals → motor torque, regen first, friction
the rest), with the genset's electrical output (``GCU_Power.GenDcPower``)
added to what the motor may draw and taken from what it may return. The
genset follows ``hvsc.strategy`` (``ecus.hvsc.genset_strategy``); its
operating point for an electrical power is read off the best-efficiency
operating line computed from the engine and generator models
(``ecus.plant.genset.operating_line``): the HVSC's calibration, the same
models the plant runs.

The genset is decided every 100 ms, the BMS's cycle (traction torque every
10 ms), so a quantisation step in a frame cannot move a switch by a tick.
Until the BMS has reported (both its limits zero, the DBC's start values, which
no pack reports) the genset stays off. Bus demand (for the strategy): the motor's DC power at the driver's request
on the torque all sources together could give (battery discharge limit plus
the genset's top power), plus the DC/DC accessory load. Whatever the
strategy asks, the genset never makes more than the bus can take: the
motor's present command, the accessory load and the battery's charge limit.
In SafeState (``ElectricHvsc``'s input monitoring) it is asked for no power
(it idles). Input monitoring adds the genset's speed plausibility: ``GCU_Status.GenSpeed``
against the speeds commanded over the last few steps.
"""

from __future__ import annotations

from typing import ClassVar

from ecus.frames import Layout
from ecus.hvsc.brakes import BrakeParams
from ecus.hvsc.electric import ElectricHvsc, ElectricHvscParams
from ecus.hvsc.genset_strategy import (Shortfall, Switch, load_following_power_w, load_following_wants_on,
                                       thermostatic_power_w, thermostatic_wants_on)
from ecus.hvsc.monitor import SAFE_STATE, Echo, MonitorParams
from ecus.plant import motor as mot
from ecus.plant.engine import EngineParams
from ecus.plant.genset import MODE_OFF, MODE_TORQUE, operating_line
from ecus.units import J_PER_WH, RPM_PER_RAD_PER_S


ENERGY_EVERY = 10  # the genset is managed every 100 ms (the BMS's cycle), the torque every 10 ms


class SeriesHvsc(ElectricHvsc):
    tx: ClassVar[Layout] = {**ElectricHvsc.tx, "HVSC_EngineCmd": ("EngineTorqueReq", "EngineSpeedReq", "EngineOnReq"),
                            "HVSC_GenCmd": ("GenTorqueReq", "GenSpeedReq", "GenControlMode")}
    rx: ClassVar[Layout] = {**ElectricHvsc.rx, "GCU_Power": ("GenDcPower",), "GCU_Status": ("GenSpeed",)}

    def __init__(self, params: ElectricHvscParams, brakes: BrakeParams, mass_kg: float, motor: mot.MotorParams,
                 ratio: float, wheel_radius_m: float, accessory_w: float, engine: EngineParams,
                 generator: mot.MotorParams, battery_wh: float, monitor: MonitorParams | None = None) -> None:
        super().__init__(params, brakes, mass_kg, motor, ratio, wheel_radius_m, accessory_w, monitor)
        if params.strategy is None or params.genset is None:
            raise ValueError("hvsc.strategy: a series hybrid needs a genset strategy")
        self.thermostatic = params.strategy == "thermostatic"
        self.control = params.genset
        self.line = operating_line(engine, generator)
        self.switch = Switch()
        self.shortfall = Shortfall()
        self.battery_j = battery_wh * J_PER_WH  # the HVSC's copy of the pack's capacity
        self.demand_w = self.power_cmd_w = self.power_cmd_before_w = 0.0
        self._ticks = 0
        self.speed_requests = Echo()
        self._out["HVSC_EngineCmd"] = {"EngineOnReq": 0, "EngineSpeedReq": 0.0, "EngineTorqueReq": 0.0}
        self._out["HVSC_GenCmd"] = {"GenControlMode": MODE_OFF, "GenSpeedReq": 0.0, "GenTorqueReq": 0.0}

    def plausibility(self, t_s: float, rx) -> dict[str, bool]:
        """The electric HVSC's checks, and the genset's: the speed the GCU reports is one of the speeds
        commanded over the last few steps (0 while off)."""
        checks = super().plausibility(t_s, rx)
        assert self.monitor is not None
        if self.monitor.fresh("GCU_Status", t_s):
            checks["GCU_Status"] = self.speed_requests.plausible(
                rx["GCU_Status"]["GenSpeed"], self.mp.genset_speed_tol_rpm, self.mp.genset_speed_tol_fraction)
        return checks

    def dc_window_w(self, rx) -> tuple[float, float]:
        draw, back = super().dc_window_w(rx)
        gen_w = -1000.0 * rx["GCU_Power"]["GenDcPower"]  # delivered to the bus
        return draw + gen_w, max(back - gen_w, 0.0)

    def own_charge_kw(self) -> float:
        """The genset's commanded power, the larger of this decision's and the one before (the BMS's
        report may show the draw of either): decided every 100 ms, it may charge a full pack beyond its
        limit while the motor's draw falls in between (the charge-balanced US06 of series-base's
        shortfall variant: 9 kW into a pack at 85 % whose charge limit is 0)."""
        return max(self.power_cmd_w, self.power_cmd_before_w) / 1000.0

    def genset_power_w(self, t_s: float, rx, torque_cmd_nm: float) -> float:
        """The strategy's electrical power for the genset now (0 = off)."""
        c, motor = self.control, self.motor
        soc = rx["BMS_Status"]["SOC"] / 100.0
        bms = rx["BMS_Limits"]
        discharge_w, charge_w = 1000.0 * bms["DischargePowerLimit"], 1000.0 * bms["ChargePowerLimit"]
        omega = rx["MCU_Status"]["MotorSpeed"] / RPM_PER_RAD_PER_S
        app = rx["DRIVER_Pedals"]["AccelPedalPos"]
        if app > 0.0:
            cap_nm, _ = mot.torque_limits_for_dc_nm(motor, omega, discharge_w + self.line.max_power_w
                                                    - self.accessory_w, 0.0)
            demand_nm = app / 100.0 * min(cap_nm, rx["MCU_Limits"]["MotorTorqueMaxPropel"])
        else:
            demand_nm = torque_cmd_nm
        demand_w = self.demand_w = mot.dc_power_w(motor, demand_nm, omega) + self.accessory_w
        if discharge_w == 0.0 and charge_w == 0.0:  # no BMS report yet (the DBC's start values): hold
            return 0.0
        short = self.shortfall.update(t_s, demand_w, discharge_w, (soc - c.soc_on) * self.battery_j, c)
        # (thermostatic: the shortfall counts only with c.shortfall_assist; genset_strategy)
        if self.thermostatic:
            want = thermostatic_wants_on(c, self.switch.on, soc, short)
        else:
            want = load_following_wants_on(c, soc, short)
        if not self.switch.request(t_s, want, c):
            return 0.0
        if self.thermostatic:
            power = thermostatic_power_w(c, soc, self.line.best_power_w, demand_w, discharge_w,
                                         self.line.max_power_w)
        else:
            power = load_following_power_w(c, soc, demand_w, discharge_w, self.line.max_power_w)
        absorb_w = mot.dc_power_w(motor, torque_cmd_nm, omega) + self.accessory_w + charge_w
        return max(0.0, min(power, absorb_w))

    def step(self, t_s: float, rx) -> dict:
        out = super().step(t_s, rx)
        if self._ticks % ENERGY_EVERY == 0:
            self.power_cmd_before_w = self.power_cmd_w
            self.power_cmd_w = self.genset_power_w(t_s, rx, out["HVSC_MotorCmd"]["MotorTorqueReq"])
        self._ticks += 1
        if out["HVSC_Status"]["HvscState"] == SAFE_STATE:   # an input is lost: no genset power (it idles)
            self.power_cmd_w = 0.0
        power = self.power_cmd_w
        on = self.switch.on
        speed, torque = self.line.point(power) if power > 0.0 else (self.line.speed_rad_per_s[0], 0.0)
        rpm = speed * RPM_PER_RAD_PER_S if on else 0.0
        engine, gen = out["HVSC_EngineCmd"], out["HVSC_GenCmd"]
        engine["EngineOnReq"] = 1 if on else 0
        engine["EngineSpeedReq"] = gen["GenSpeedReq"] = rpm
        engine["EngineTorqueReq"] = torque if on else 0.0
        gen["GenTorqueReq"] = -torque if on else 0.0
        gen["GenControlMode"] = MODE_TORQUE if on else MODE_OFF
        self.speed_requests.push(rpm)
        return out

    def snapshot(self) -> dict[str, float]:
        snap = super().snapshot()
        snap.update({"genset_on": float(self.switch.on), "genset_power_cmd_w": self.power_cmd_w,
                     "bus_demand_w": self.demand_w, "genset_switches": float(self.switch.switches)})
        return snap
