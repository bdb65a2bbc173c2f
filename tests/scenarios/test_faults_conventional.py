"""Every fault kind against the conventional car's HVSC: detected within 3 cycle times of its message,
SafeState (no engine torque request, engine idling), DiagCode on the bus, recovery once the fault clears."""

from __future__ import annotations

import pytest

from hil.pytest_plugin import assert_within_ms

VEHICLE = "conv-100kw"
CRUISE = [(0.0, 30.0, 0.0), (3.0, 30.0, 0.0)]  # 30 % accelerator for 3 s
START_S, END_S = 1.0, 1.5
READY, DEGRADED, SAFE_STATE = 1, 2, 3
TIMEOUT, E2E, RANGE, PLAUSIBILITY, LOST_FRAMES = 0x10, 0x20, 0x30, 0x40, 0x50
INPUT = {"DRIVER_Pedals": 1, "ECM_Limits": 2, "ECM_Status": 3}  # the HVSC's inputs, sorted

# spec, the fault class and input of the first DiagCode, the delay (lockstep, ms) to SafeState; E2E errors
# are detected at the first bad frame (Degraded) and reach SafeState at the second
CASES = {
    "drop": (f"drop:ECM_Status@{START_S}s+0.5s", TIMEOUT, "ECM_Status", 30.0),
    "delay": (f"delay:ECM_Status@{START_S}s+0.5s,by=50ms", TIMEOUT, "ECM_Status", 30.0),
    "duplicate": (f"duplicate:ECM_Limits@{START_S}s+0.5s", E2E, "ECM_Limits", 20.0),
    "corrupt": (f"corrupt:DRIVER_Pedals@{START_S}s+0.5s", E2E, "DRIVER_Pedals", 20.0),
    "freeze": (f"freeze:ECM_Limits@{START_S}s+0.5s", E2E, "ECM_Limits", 20.0),
    "stuck": (f"stuck:ECM_Status.EngineTorque@{START_S}s+0.5s,value=150", PLAUSIBILITY, "ECM_Status", 30.0),
    "range": (f"range:DRIVER_Pedals.AccelPedalPos@{START_S}s+0.5s", RANGE, "DRIVER_Pedals", 10.0),
    "babble": (f"babble:VDS@{START_S}s+0.5s", TIMEOUT, "DRIVER_Pedals", 30.0),
    "busoff": (f"busoff:ECM@{START_S}s+0.5s", TIMEOUT, "ECM_Limits", 30.0),
}
CYCLE_MS = 10.0  # every input above is a 10 ms message


@pytest.mark.parametrize("kind", sorted(CASES))
def test_fault_is_detected_and_reaches_the_safe_state(bench, can_bus, faults, kind):
    spec, cls, target, delay_ms = CASES[kind]
    bench.load(VEHICLE, pedals=CRUISE)
    faults.add(spec)
    [entry] = faults.report
    assert bench.result.mode == ("realtime" if bench.realtime else "lockstep")
    assert entry["detected_ms"] is not None and entry["entered_ms"] <= 3 * CYCLE_MS, entry
    if not bench.realtime:
        assert entry["entered_ms"] == pytest.approx(delay_ms)
        assert entry["detected_ms"] == pytest.approx(CYCLE_MS if cls == E2E else delay_ms)
    assert entry["state"] == "SafeState" and entry["diag_code"] == (cls << 8) | INPUT[target], entry
    assert entry["frames_affected"] > 0
    t_det = START_S + entry["entered_ms"] / 1e3
    if kind == "babble":  # the flood (id 0) wins every arbitration: the HVSC's own frames are lost too
        assert len(bench.log.times[0x000]) >= 400
        assert not can_bus.frames("HVSC_EngineCmd") or all(
            not START_S + 0.01 < t < END_S for t, _ in can_bus.frames("HVSC_EngineCmd"))
    else:  # the reaction, as the bus saw it: no engine torque asked, the engine kept running (idle)
        bench.advance(t_det + 0.02)
        assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") == 0.0
        assert bench.signal("HVSC_EngineCmd.EngineOnReq") == 1
        _, status = can_bus.expect("HVSC_Status", after_s=t_det, within_ms=100, HvscState=SAFE_STATE)
        assert status["DiagCode"] in entry["diag_codes"]
    # recovery: back to Ready within the healing time after the fault cleared, torque asked again
    assert entry["recovered_s"] is not None and entry["recovery_ms"] <= 300, entry
    bench.advance(entry["recovered_s"] + 0.02)
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") > 5.0
    can_bus.expect("HVSC_Status", after_s=entry["recovered_s"], within_ms=100, HvscState=READY, DiagCode=0)


def test_one_lost_frame_is_tolerated_as_degraded(bench, faults):
    bench.load(VEHICLE, pedals=CRUISE)
    faults.add(f"drop:ECM_Status@{START_S}s")
    [entry] = faults.report
    assert entry["frames_affected"] == 1
    assert entry["state"] == "Degraded" and entry["diag_code"] == (LOST_FRAMES << 8) | INPUT["ECM_Status"]
    assert entry["detected_ms"] <= 2 * CYCLE_MS + 1.0
    bench.advance(START_S + 0.05)
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") > 5.0  # torque kept: degraded, not safe


def test_without_the_monitoring_the_fault_goes_unnoticed(bench, faults):
    bench.load(VEHICLE, pedals=CRUISE, overrides={"monitor.enabled": False})
    faults.add(CASES["stuck"][0])
    [entry] = faults.report
    assert entry["detected_ms"] is None and entry["state"] == "Ready"
    bench.advance(START_S + 0.2)
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") > 5.0   # still driving on a lying input
    assert bench.signal("HVSC_Status.HvscState") == READY


def test_friction_brakes_stay_available_in_the_safe_state(bench, faults):
    bench.load(VEHICLE, pedals=[(0.0, 40.0, 0.0), (1.2, 40.0, 0.0), (1.2, 0.0, 50.0), (2.5, 0.0, 50.0)])
    faults.add("busoff:ECM@1s+1s")
    [entry] = faults.report
    assert entry["state"] == "SafeState"
    bench.advance(1.4)
    assert bench.signal("HVSC_Status.HvscState") == SAFE_STATE
    assert bench.signal("HVSC_BrakeCmd.FrictionBrakeReq") > 1000.0
    assert bench.signal("VDS_Status.BrakeForce") > 1000.0


def test_faults_are_deterministic_in_lockstep(bench, faults, hil_network):
    if bench.realtime:
        pytest.skip("virtual time only")
    from hil.pytest_plugin import HilBench, FaultPlan
    reports = []
    for _ in range(2):
        b = HilBench(hil_network).load(VEHICLE, pedals=CRUISE)
        FaultPlan(b).add(CASES["delay"][0])
        reports.append((b.run().faults, b.series("ECM_Status.EngineTorque")[1].tolist()))
    assert reports[0] == reports[1]
