"""The README's example test, kept true."""


def test_ecm_timeout_reaches_the_safe_state(bench, can_bus, faults):
    bench.load("conv-100kw", pedals=[(0, 30, 0), (3, 30, 0)])    # 30 % accelerator for 3 s
    faults.add("drop:ECM_Status@1s+0.5s")
    [fault] = faults.report                                       # runs the bench (lockstep by default)
    assert fault["detected_ms"] <= 30 and fault["state"] == "SafeState"
    bench.run_until(lambda: bench.signal("HVSC_Status.HvscState") == 3, timeout_s=1.5)
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") == 0    # no torque request: the engine idles
    can_bus.expect("HVSC_Status", after_s=1.5, within_ms=400, HvscState=1)   # Ready again
