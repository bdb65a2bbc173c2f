"""Input monitoring of the electrified HVSCs (bev, series-phev, pttr-phev; series-base for the genset):
every fault kind detected within 3 cycle times of its message, SafeState entered (no motor torque,
propelling or regenerating; friction takes the braking; the series genset asked for no power, idling;
the parallel car's engine off), DiagCode on the bus, recovery once the fault clears; the plausibility
checks (motor torque, SOC jump, BMS limits against the draw, genset speed, the parallel engine's
torque); without the monitoring nothing is detected."""

from __future__ import annotations

import pytest

from ecus.hvsc.brakes import max_brake_force_n
from hil.vehicles import load_vehicle

READY, DEGRADED, SAFE_STATE = 1, 2, 3
TIMEOUT, E2E, RANGE, PLAUSIBILITY, LOST_FRAMES = 0x10, 0x20, 0x30, 0x40, 0x50
CRUISE = [(0.0, 30.0, 0.0), (3.0, 30.0, 0.0)]   # 30 % accelerator for 3 s
BRAKING = [(0.0, 40.0, 0.0), (1.2, 40.0, 0.0), (1.2, 0.0, 50.0), (2.5, 0.0, 50.0)]
START_S = 1.0
VEHICLES = ("bev", "series-phev", "pttr-phev")
_ELECTRIC = ("BMS_Limits", "BMS_Status", "DRIVER_Pedals", "MCU_Limits", "MCU_Status", "VDS_Status")
#: each HVSC's inputs (its ``rx``), sorted: the low byte of DiagCode is the index + 1
INPUTS = {"bev": sorted(_ELECTRIC), "series-phev": sorted(_ELECTRIC + ("GCU_Power", "GCU_Status")),
          "pttr-phev": sorted(_ELECTRIC + ("ECM_Limits", "ECM_Status"))}

# spec, the fault class and input of the first DiagCode, the delay (lockstep, ms) to SafeState; E2E
# errors are detected at the first bad frame (Degraded) and reach SafeState at the second. Every
# message here is a 10 ms one.
CASES = {
    "drop": (f"drop:MCU_Status@{START_S}s+0.5s", TIMEOUT, "MCU_Status", 30.0),
    "delay": (f"delay:MCU_Status@{START_S}s+0.5s,by=50ms", TIMEOUT, "MCU_Status", 30.0),
    "duplicate": (f"duplicate:MCU_Limits@{START_S}s+0.5s", E2E, "MCU_Limits", 20.0),
    "corrupt": (f"corrupt:DRIVER_Pedals@{START_S}s+0.5s", E2E, "DRIVER_Pedals", 20.0),
    "freeze": (f"freeze:MCU_Limits@{START_S}s+0.5s", E2E, "MCU_Limits", 20.0),
    "stuck": (f"stuck:MCU_Status.MotorTorque@{START_S}s+0.5s,value=-300", PLAUSIBILITY, "MCU_Status", 30.0),
    "range": (f"range:DRIVER_Pedals.AccelPedalPos@{START_S}s+0.5s", RANGE, "DRIVER_Pedals", 10.0),
    "babble": (f"babble:VDS@{START_S}s+0.5s", TIMEOUT, "DRIVER_Pedals", 30.0),
    "busoff": (f"busoff:MCU@{START_S}s+0.5s", TIMEOUT, "MCU_Limits", 30.0),
}
CYCLE_MS = 10.0


def code(vehicle: str, cls: int, message: str) -> int:
    return cls << 8 | INPUTS[vehicle].index(message) + 1


def assert_safe_outputs(bench, vehicle: str) -> None:
    """SafeState as the bus sees it: no motor torque; the genset asked for no power; the engine off."""
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq") == 0.0
    if vehicle.startswith("series"):
        assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") == 0.0
        assert bench.signal("HVSC_GenCmd.GenTorqueReq") == 0.0
    if vehicle.startswith("pttr"):
        assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") == 0.0
        assert bench.signal("HVSC_EngineCmd.EngineOnReq") == 0


@pytest.mark.parametrize("kind", sorted(CASES))
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_fault_is_detected_and_reaches_the_safe_state(bench, can_bus, faults, vehicle, kind):
    spec, cls, target, delay_ms = CASES[kind]
    bench.load(vehicle, pedals=CRUISE)
    faults.add(spec)
    [entry] = faults.report
    assert entry["detected_ms"] is not None and entry["entered_ms"] <= 3 * CYCLE_MS, entry
    if not bench.realtime:
        assert entry["entered_ms"] == pytest.approx(delay_ms)
        assert entry["detected_ms"] == pytest.approx(CYCLE_MS if cls == E2E else delay_ms)
    assert entry["state"] == "SafeState" and entry["diag_code"] == code(vehicle, cls, target), entry
    assert entry["frames_affected"] > 0
    t_det = START_S + entry["entered_ms"] / 1e3
    if kind == "babble":  # the flood (id 0) wins every arbitration: the HVSC's own frames are lost too
        assert not can_bus.frames("HVSC_MotorCmd") or all(
            not START_S + 0.01 < t < START_S + 0.5 for t, _ in can_bus.frames("HVSC_MotorCmd"))
    else:
        bench.advance(t_det + 0.02)
        assert_safe_outputs(bench, vehicle)
        _, status = can_bus.expect("HVSC_Status", after_s=t_det, within_ms=100, HvscState=SAFE_STATE)
        assert status["DiagCode"] in entry["diag_codes"]
    assert entry["recovered_s"] is not None and entry["recovery_ms"] <= 300, entry
    bench.advance(entry["recovered_s"] + 0.02)
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq") > 5.0
    can_bus.expect("HVSC_Status", after_s=entry["recovered_s"], within_ms=100, HvscState=READY, DiagCode=0)


@pytest.mark.parametrize("kind", sorted(CASES))
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_without_the_monitoring_nothing_is_detected(bench, faults, vehicle, kind):
    bench.load(vehicle, pedals=CRUISE, overrides={"monitor.enabled": False})
    faults.add(CASES[kind][0])
    [entry] = faults.report
    assert entry["detected_ms"] is None and entry["state"] == "Ready", entry
    bench.advance(START_S + 0.6)
    assert bench.signal("HVSC_Status.HvscState") == READY


# the 100 ms BMS frames (a timeout, the SOC's range, the plausibility checks) and of the genset: (vehicle, spec, class, input, the
# message's cycle, ms). A held SOC far from the pack's is a jump; a pack current the limits cannot cover
# makes the limits implausible; a genset turning while commanded off (or at another speed) is implausible.
BMS_CASES = {
    "bms timeout": ("drop:BMS_Limits@1s+0.5s", TIMEOUT, "BMS_Limits", 100.0),
    "soc jump": ("stuck:BMS_Status.SOC@1s+0.5s,value=20", PLAUSIBILITY, "BMS_Status", 100.0),
    "soc range": ("range:BMS_Status.SOC@1s+0.5s", RANGE, "BMS_Status", 100.0),
    "draw beyond limits": ("stuck:BMS_Status.PackCurrent@1s+0.5s,value=2000", PLAUSIBILITY, "BMS_Limits", 100.0),
}


@pytest.mark.parametrize("case", sorted(BMS_CASES))
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_the_bms_reports_are_checked(bench, faults, vehicle, case):
    spec, cls, target, cycle_ms = BMS_CASES[case]
    bench.load(vehicle, pedals=CRUISE)
    faults.add(spec)
    [entry] = faults.report
    assert entry["state"] == "SafeState" and entry["diag_code"] == code(vehicle, cls, target), entry
    assert entry["entered_ms"] <= 3 * cycle_ms, entry
    bench.advance(START_S + entry["entered_ms"] / 1e3 + 0.02)
    assert_safe_outputs(bench, vehicle)
    assert entry["recovered_s"] is not None and entry["recovery_ms"] <= 300, entry


@pytest.mark.parametrize("vehicle", ("series-phev", "series-base"))
def test_the_genset_speed_is_checked(bench, faults, vehicle):
    bench.load(vehicle, pedals=CRUISE)
    faults.add("stuck:GCU_Status.GenSpeed@1s+0.5s,value=3000")
    [entry] = faults.report
    assert entry["state"] == "SafeState", entry
    assert entry["diag_code"] == PLAUSIBILITY << 8 | INPUTS["series-phev"].index("GCU_Status") + 1
    assert entry["entered_ms"] <= 3 * CYCLE_MS, entry


def test_the_parallel_engine_torque_is_checked(bench, faults):
    bench.load("pttr-phev", pedals=CRUISE)
    faults.add("stuck:ECM_Status.EngineTorque@1s+0.5s,value=150")   # the engine is off: it makes none
    [entry] = faults.report
    assert entry["state"] == "SafeState" and entry["diag_code"] == code("pttr-phev", PLAUSIBILITY, "ECM_Status")
    assert entry["entered_ms"] <= 3 * CYCLE_MS, entry


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_in_the_safe_state_friction_takes_the_whole_brake_demand(bench, faults, vehicle):
    bench.load(vehicle, pedals=BRAKING)
    faults.add("busoff:MCU@1.3s+1s")
    [entry] = faults.report
    assert entry["state"] == "SafeState"
    bench.advance(1.5)
    assert bench.signal("HVSC_Status.HvscState") == SAFE_STATE
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq") == 0.0       # no regen either
    params = load_vehicle(vehicle).params
    demand_n = 0.5 * max_brake_force_n(params.brakes, params.glider.mass_kg)   # 50 % of the pedal
    assert bench.signal("HVSC_BrakeCmd.FrictionBrakeReq") == pytest.approx(demand_n, rel=0.01)
    assert bench.signal("VDS_Status.BrakeForce") > 1000.0


def test_the_series_genset_is_asked_for_no_power_in_the_safe_state(bench, faults):
    bench.load("series-base", pedals=CRUISE, overrides={"battery.initial_soc": 0.38})   # genset on at once
    faults.add("drop:BMS_Status@1s+0.5s")
    [entry] = faults.report
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq", at_s=0.95) > 10.0
    assert entry["state"] == "SafeState"
    bench.advance(1.0 + entry["entered_ms"] / 1e3 + 0.02)
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") == 0.0
    assert bench.signal("HVSC_GenCmd.GenTorqueReq") == 0.0
    assert bench.signal("HVSC_EngineCmd.EngineOnReq") == 1      # it idles
