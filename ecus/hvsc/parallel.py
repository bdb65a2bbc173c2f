"""HVSC of a parallel hybrid (docs/models.md §11): the five modes, regen-first braking, the engine's floor.

Combines the conventional car's engine command with the electric car's machine limits
(``ElectricHvsc.limits_nm``: the MCU's torque limits and the BMS's power window less the DC/DC
accessory load) and its regen-first braking. The logic itself is ``ecus.hvsc.parallel_modes``.

Each 10 ms tick:
1. the driver's demand: accelerator × the wheel force engine (WOT at the speed the gearbox would
   turn it, the HVSC's copies of the engine model and of the TCM's shift logic, on the same vehicle
   speed and pedal the TCM sees, so the engine torque asked for is for the speed it will turn at)
   and machine could give now; brake pedal × the
   maximum brake force (docs/models.md §7);
2. braking (brake pedal pressed): for the first ``braking_engine_off_s`` (5 s) the mode of the
   propelling phase goes on (an engine that is on stays at its floor, its power regenerated with
   the brake demand); after that mode 5: engine off, regen first, friction the rest;
3. propelling: the mode from the latched SOC state first (held until the BMS has reported: both its
   limits at zero and SOC 0 are the DBC's start values, which no pack in its window reports), then
   the demand (``parallel_modes``: ``five_modes_high`` or, strategy ``demand_assist``,
   ``demand_is_high``), and its torque split; a mode whose engine cannot run at 10 kW or more here
   (too slow, or its surplus cannot be absorbed) is driven electrically and reported as mode 1.
   ``engine_min_on_s`` (the plug-in's 30 s engine-on timer; 0 = none): an engine the SOC-low state
   started less than that long ago is not switched off by mode 1, which becomes mode 2 (on its line)
   where it can run; mode 5 still switches it off. An engine started for a high demand with the SOC
   high (mode 4) is not held: charge depletion uses the engine only while the machine falls short.

The machine is enabled only while it is asked for torque (an idle inverter is switched off: no
standby loss, and the reducer coasts without drag). Input monitoring (``ecus.hvsc.monitor``, as
the electric HVSC, and the engine's torque plausibility as the conventional HVSC's: ``ECM_Status``
against the requests, within ``ECM_Limits``): in SafeState no engine or machine torque is asked
(the engine off, no regeneration), the friction brakes take the whole brake demand. The mode goes on the bus as ``HVSC_DriveCmd.HvscMode`` with the gear and
the wheel-torque demand (``PropulsionTorqueReq``, N·m at the wheels).

Belted machine (BAS, ``coupling: engine_belt``): the machine turns with the engine, so it cannot
drive alone: the car is electric only at rest (start/stop, mode 1 with nothing to drive) and mode 1
becomes mode 4 (the machine first, the engine the rest, at least its floor). While the launch device
slips (the gearbox input below idle speed) a belted car's engine follows the demand below its floor:
nothing else can launch it, and 10 kW through a slipping converter would lurch it forward.
"""

from __future__ import annotations

from typing import ClassVar

from ecus.frames import Layout
from ecus.hvsc.brakes import BrakeParams, set_brake_command
from ecus.hvsc.electric import ElectricHvsc, ElectricHvscParams, regen_share
from ecus.hvsc.monitor import PEDAL_RANGE_PCT, READY, SAFE_STATE, Echo, MonitorParams
from ecus.hvsc import parallel_modes as pm
from ecus.plant import engine as eng
from ecus.plant.gearbox import GearboxParams, ShiftLogic, launch_multiplication, overall_ratio
from ecus.plant.motor import MotorParams, torque_limits_for_dc_nm
from ecus.units import KPH_PER_M_PER_S, RPM_PER_RAD_PER_S


#: the floor is asked with this margin: the request is rounded to the frame's 0.1 N·m and the engine's
#: speed moves a little between the request and the tick it acts (measured: up to 0.15 % short)
FLOOR_MARGIN = 1.01
#: the machine's limits are asked one step of ``MotorTorqueReq`` (0.1 N·m) short, so that the frame's
#: rounding never takes the DC power past the BMS's limit
TORQUE_REQ_STEP_NM = 0.1


def launch_speed_rad_per_s(engine: eng.EngineParams, floor_w: float, belted: bool) -> float:
    """The engine's lowest speed while the launch device slips: idle for a belted car (whose engine
    follows the demand while slipping), else the speed where WOT makes the floor (``parallel_modes``)."""
    return engine.idle_rad_per_s if belted else pm.launch_speed_rad_per_s(engine, floor_w)


class ParallelHvsc(ElectricHvsc):
    tx: ClassVar[Layout] = {**ElectricHvsc.tx, "HVSC_EngineCmd": ("EngineTorqueReq", "EngineSpeedReq", "EngineOnReq"),
                            "HVSC_DriveCmd": ("GearReq", "HvscMode", "PropulsionTorqueReq")}
    rx: ClassVar[Layout] = {**ElectricHvsc.rx, "ECM_Status": ("EngineTorque", "EngineSpeed"),
                            "ECM_Limits": ("EngineTorqueMax",)}

    def __init__(self, params: ElectricHvscParams, control: pm.ParallelControlParams, brakes: BrakeParams,
                 mass_kg: float, engine: eng.EngineParams, gearbox: GearboxParams, motor: MotorParams,
                 reducer_ratio: float | None, wheel_radius_m: float, accessory_w: float, cycle_name: str,
                 monitor: MonitorParams | None = None) -> None:
        belted = control.coupling == "engine_belt"
        ratio = control.belt_ratio if belted else reducer_ratio
        assert ratio is not None, "a through-the-road car has a reducer"
        super().__init__(params, brakes, mass_kg, motor, ratio,
                         wheel_radius_m, accessory_w, monitor)
        self.c = control
        self.engine = engine
        self.gearbox = gearbox
        self.r = wheel_radius_m
        self.belted = belted
        self.line = pm.min_bsfc_line(engine)
        self.shifts = ShiftLogic(gearbox, wheel_radius_m, engine.redline_rad_per_s, cycle_name)
        self.gear = 1
        assist = control.strategy == "demand_assist"  # the rule before the revision: no timer, the machine's power
        self.threshold_w = 1000.0 * motor.power_max_kw if assist else control.demand_high_kw.for_cycle(cycle_name)
        self.engine_min_on_s = 0.0 if assist else control.engine_min_on_s
        self.floor_w = 1000.0 * control.engine_min_power_kw * FLOOR_MARGIN
        self.launch_rad_per_s = launch_speed_rad_per_s(engine, self.floor_w, belted)
        self.braking_s = 0.0
        self.engine_on_s = 0.0
        self.started_for_charge = False  # the engine was started by the SOC-low state (the timer holds it)
        self.braking_engine_off_s = control.braking_engine_off_s
        self.soc_low = False
        self.mode = pm.ELECTRIC
        self.engine_nm = 0.0
        self.demand_w = 0.0
        self.engine_requests = Echo()
        self._out["HVSC_EngineCmd"] = {"EngineOnReq": 0, "EngineSpeedReq": 0.0, "EngineTorqueReq": 0.0}
        self._out["HVSC_DriveCmd"] = {"GearReq": 1, "HvscMode": pm.ELECTRIC, "PropulsionTorqueReq": 0.0}

    def plausibility(self, t_s: float, rx) -> dict[str, bool]:
        """The electric HVSC's checks, and the conventional car's of the engine: the torque the ECM
        reports is one of the last requests within its ``EngineTorqueMax`` (0 while it is off)."""
        checks = super().plausibility(t_s, rx)
        assert self.monitor is not None
        if self.monitor.fresh("ECM_Status", t_s):
            checks["ECM_Status"] = self.engine_requests.plausible(
                rx["ECM_Status"]["EngineTorque"], self.mp.torque_tol_nm, self.mp.torque_tol_fraction,
                0.0, rx["ECM_Limits"]["EngineTorqueMax"])
        return checks

    def machine_limits_nm(self, rx, engine_rad_per_s: float) -> tuple[float, float]:
        """``(propel, regen)`` machine torque now. A belted machine's DC window is priced at the faster of
        the speed it will turn at (``belt_ratio`` × the engine's) and the MCU's last report: a gear
        shift moves the speed, and the torque may act a tick before or after it."""
        if not self.belted:
            return self.limits_nm(rx)
        mcu = rx["MCU_Limits"]
        omega = max(self.c.belt_ratio * engine_rad_per_s, rx["MCU_Status"]["MotorSpeed"] / RPM_PER_RAD_PER_S)
        propel, regen = torque_limits_for_dc_nm(self.motor, omega, *self.dc_window_w(rx))
        return min(propel, mcu["MotorTorqueMaxPropel"]), min(regen, mcu["MotorTorqueMaxRegen"])

    @staticmethod
    def _running_rad_per_s(rx, w_e: float) -> float:
        """The engine's speed in the ECM's last report (rad/s), or ``w_e`` while it is off. At a
        downshift the torque acts a period before the speed rises: the floor is priced at the slower."""
        reported = rx["ECM_Status"]["EngineSpeed"] / RPM_PER_RAD_PER_S
        return reported if reported > 0.0 else w_e

    def situation(self, rx, app_pct: float) -> pm.Situation:
        """The tick's forces and torques from the frames (see ``parallel_modes.Situation``)."""
        v = rx["VDS_Status"]["VehicleSpeed"] / KPH_PER_M_PER_S
        gear = self.gear = self.shifts.update(v, app_pct)
        w_in = v / self.r * overall_ratio(self.gearbox, gear)
        w_e = max(w_in, self.launch_rad_per_s)
        # the slipping launch device multiplies the gearbox input torque (up to its stall ratio)
        k_e = overall_ratio(self.gearbox, gear) * launch_multiplication(self.gearbox, w_e, w_in) / self.r
        k_m = self.c.belt_ratio * k_e if self.belted else self.n_per_nm
        propel, regen = self.machine_limits_nm(rx, w_e)
        propel, regen = self.torque_limits_nm = (max(propel - TORQUE_REQ_STEP_NM, 0.0),
                                                 max(regen - TORQUE_REQ_STEP_NM, 0.0))
        wot = eng.wot_torque_nm(self.engine, w_e)
        floor = self.floor_w / min(w_e, self._running_rad_per_s(rx, w_e))
        if self.belted:  # nothing else can launch the car (see the module's docstring)
            slipping = w_in <= self.engine.idle_rad_per_s
            floor = 0.0 if slipping else min(floor, wot)
        available_n = k_e * wot + k_m * propel
        return pm.Situation(demand_n=app_pct / 100.0 * available_n,
                            speed_m_per_s=v,
                            engine_rad_per_s=w_e, k_e=k_e, k_m=k_m, engine_wot_nm=wot, motor_propel_nm=propel,
                            motor_regen_nm=regen, bsfc_nm=self.line.torque_at(w_e), floor_nm=floor)

    def _high_demand(self, s: pm.Situation) -> bool:
        """Whether the demand is high (``parallel_modes``; with ``high_demand: false`` only where the
        low-demand mode cannot meet it, which on the drive cycles a machine that meets every demand
        never is: there the engine is on its line or off)."""
        if self.c.strategy == "demand_assist":
            return pm.demand_is_high(s, self.threshold_w, self.c.electric_drive)
        threshold_w = self.threshold_w if self.c.high_demand else float("inf")
        if self.engine_nm > 0.0:  # hysteresis: a running engine stops below the threshold less the band
            threshold_w -= 1000.0 * self.c.demand_high_hysteresis_kw
        return pm.five_modes_high(s, threshold_w, self.soc_low, self.c.electric_drive)

    def _propel(self, s: pm.Situation, app_pct: float) -> tuple[int, float, float]:
        """``(mode, engine, machine)`` while propelling (or coasting)."""
        if self.belted and s.speed_m_per_s <= 0.0 and app_pct <= 0.0:
            return pm.ELECTRIC, 0.0, 0.0  # start/stop: at rest with nothing asked, the engine is off
        mode = pm.choose_mode(self.soc_low, self._high_demand(s))
        if mode == pm.ELECTRIC and self.started_for_charge and 0.0 < self.engine_on_s < self.engine_min_on_s:
            mode = pm.BSFC_LOAD  # the engine-on timer: it stays on, on its line
        if self.belted and mode == pm.ELECTRIC:
            mode = pm.MOTOR_FIRST
        if mode == pm.ELECTRIC:
            return (mode, *pm.split_nm(mode, s))
        engine, machine = pm.split_nm(mode, s)
        if not self.belted and (not pm.engine_feasible(s)
                                or (mode == pm.BSFC_LOAD and not pm.surplus_absorbable(s, engine))):
            return (pm.ELECTRIC, *pm.split_nm(pm.ELECTRIC, s))
        return mode, engine, machine

    def step(self, t_s: float, rx) -> dict:
        pedals = rx["DRIVER_Pedals"]
        state = self.check_inputs(t_s, rx)
        lo, hi = PEDAL_RANGE_PCT
        app, bpp = (min(max(x, lo), hi) for x in (pedals["AccelPedalPos"], pedals["BrakePedalPos"]))
        soc = rx["BMS_Status"]["SOC"] / 100.0
        bms = rx["BMS_Limits"]
        if soc > 0.0 and (bms["DischargePowerLimit"] > 0.0 or bms["ChargePowerLimit"] > 0.0):  # BMS reported
            self.soc_low = soc <= self.c.soc_low or (self.soc_low and soc <= self.c.soc_high)
        s = self.situation(rx, app)
        brake_n = bpp / 100.0 * self.brake_max_n
        self.braking_s = self.braking_s + self.period_s if bpp > 0.0 else 0.0
        friction = 0.0
        if bpp > 0.0:
            if self.braking_s > self.braking_engine_off_s:
                self.mode = pm.BRAKING
            engine = 0.0
            if self.mode != pm.BRAKING and self.engine_nm > 0.0 and (pm.engine_feasible(s) or self.belted):
                engine = s.floor_nm  # the propelling mode goes on: the engine at its floor
            share = regen_share(self.p, s.speed_m_per_s * KPH_PER_M_PER_S)
            machine, friction = pm.braking_split(s, brake_n, share, engine)
            s = s._replace(demand_n=0.0)
        else:
            self.mode, engine, machine = self._propel(s, app)
        if state == SAFE_STATE:  # no propulsion, no regeneration: the engine off, friction takes the braking
            engine, machine, friction = 0.0, 0.0, brake_n
        if engine > 0.0 and self.engine_on_s == 0.0:
            self.started_for_charge = self.soc_low
        self.engine_on_s = self.engine_on_s + self.period_s if engine > 0.0 else 0.0
        self.engine_nm = engine
        self.demand_w = (s.demand_n - brake_n) * s.speed_m_per_s
        on = engine > 0.0
        cmd = self._out["HVSC_EngineCmd"]
        cmd["EngineOnReq"] = 1 if on else 0
        cmd["EngineTorqueReq"] = engine
        motor = self._out["HVSC_MotorCmd"]
        motor["MotorTorqueReq"] = machine
        motor["MotorEnable"] = 1 if machine != 0.0 else 0  # idle inverter off: no standby loss, no drag
        self.engine_requests.push(engine)
        self.motor_requests.push(machine)
        brake = self._out["HVSC_BrakeCmd"]
        set_brake_command(brake, bpp, self.brake_max_n)
        brake["FrictionBrakeReq"] = friction
        status = self._out["HVSC_Status"]
        if state != READY:
            assert self.monitor is not None  # only the monitor leaves READY
            status["HvscState"], status["DiagCode"] = state, self.monitor.diag_code
        else:
            status["HvscState"], status["DiagCode"] = READY, 0
        drive = self._out["HVSC_DriveCmd"]
        drive["HvscMode"] = self.mode
        drive["GearReq"] = self.gear
        drive["PropulsionTorqueReq"] = (s.demand_n - brake_n) * self.r
        return self._out

    def snapshot(self) -> dict[str, float]:
        snap = super().snapshot()
        snap.update({"mode": float(self.mode), "engine_on": float(self.engine_nm > 0.0),
                     "engine_torque_req_nm": self.engine_nm, "demand_w": self.demand_w,
                     "soc_low": float(self.soc_low), "braking_s": self.braking_s})
        return snap
