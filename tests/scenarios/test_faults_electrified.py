"""Input monitoring of the electrified HVSCs (bev, series): a lost input → SafeState, no motor torque
propelling or regenerating (friction takes the braking), the series genset asked for no power; recovery
once the fault clears; without the monitoring the loss goes unnoticed."""

from __future__ import annotations

import pytest

READY, SAFE_STATE = 1, 3
TIMEOUT = 0x10
CRUISE = [(0.0, 30.0, 0.0), (3.0, 30.0, 0.0)]   # 30 % accelerator for 3 s
BRAKING = [(0.0, 40.0, 0.0), (1.2, 40.0, 0.0), (1.2, 0.0, 50.0), (2.5, 0.0, 50.0)]


@pytest.mark.parametrize("vehicle,message,cycle_ms", [("bev", "MCU_Limits", 10.0), ("bev", "BMS_Limits", 100.0),
                                                      ("series-base", "GCU_Power", 10.0)])
def test_a_lost_input_reaches_the_safe_state_and_recovers(bench, can_bus, faults, vehicle, message, cycle_ms):
    bench.load(vehicle, pedals=CRUISE)
    faults.add(f"drop:{message}@1s+0.5s")
    [entry] = faults.report
    assert entry["state"] == "SafeState" and entry["diag_code"] >> 8 == TIMEOUT, entry
    assert entry["entered_ms"] <= 3 * cycle_ms + 10.0, entry
    t_det = 1.0 + entry["entered_ms"] / 1e3
    bench.advance(t_det + 0.02)
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq") == 0.0
    can_bus.expect("HVSC_Status", after_s=t_det, within_ms=100, HvscState=SAFE_STATE)
    assert entry["recovered_s"] is not None and entry["recovery_ms"] <= 300, entry
    bench.advance(entry["recovered_s"] + 0.02)
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq") > 5.0
    can_bus.expect("HVSC_Status", after_s=entry["recovered_s"], within_ms=100, HvscState=READY, DiagCode=0)


def test_in_the_safe_state_friction_takes_the_whole_brake_demand(bench, faults):
    bench.load("bev", pedals=BRAKING)
    faults.add("busoff:MCU@1.3s+1s")
    [entry] = faults.report
    assert entry["state"] == "SafeState"
    bench.advance(1.5)
    assert bench.signal("HVSC_Status.HvscState") == SAFE_STATE
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq") == 0.0       # no regen either
    assert bench.signal("HVSC_BrakeCmd.FrictionBrakeReq") > 0.9 * 0.5 * 0.9 * 9.81 * 2000.0


def test_the_series_genset_is_asked_for_no_power_in_the_safe_state(bench, faults):
    bench.load("series-base", pedals=CRUISE, overrides={"battery.initial_soc": 0.38})   # genset on at once
    faults.add("drop:BMS_Status@1s+0.5s")
    [entry] = faults.report
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq", at_s=0.95) > 10.0
    assert entry["state"] == "SafeState"
    bench.advance(1.0 + entry["entered_ms"] / 1e3 + 0.02)
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") == 0.0
    assert bench.signal("HVSC_GenCmd.GenTorqueReq") == 0.0


def test_without_the_monitoring_the_loss_goes_unnoticed(bench, faults):
    bench.load("bev", pedals=CRUISE, overrides={"monitor.enabled": False})
    faults.add("drop:BMS_Limits@1s+0.5s")
    [entry] = faults.report
    assert entry["detected_ms"] is None and entry["state"] == "Ready"
    bench.advance(1.4)
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq") > 5.0       # still driving on stale limits
