"""What the plugin refuses instead of silently ignoring: faults and frames added after the run, faults
that start after it and frames sent after its last tick (the CLI refuses late faults too)."""

from __future__ import annotations

import pytest

from hil.faults import FaultSpecError

PEDALS = [(0.0, 30.0, 0.0), (2.0, 30.0, 0.0)]  # a 2 s run


def test_faults_and_frames_after_the_run_are_refused(bench, can_bus, faults):
    bench.load("conv-100kw", pedals=PEDALS).run()
    with pytest.raises(RuntimeError, match="has run already"):
        faults.add("drop:ECM_Status@1s+0.5s")
    with pytest.raises(RuntimeError, match="has run already"):
        faults.inject("drop", "ECM_Status", 1.0)
    with pytest.raises(RuntimeError, match="has run already"):
        can_bus.send("DRIVER_Pedals", at_s=1.0, AccelPedalPos=80.0)
    assert faults.report == [] and bench.injector_specs == []


def test_a_fault_starting_after_the_run_is_refused(bench, faults):
    bench.load("conv-100kw", pedals=PEDALS)
    faults.add("drop:ECM_Status@10s")
    with pytest.raises(FaultSpecError, match="starts at 10 s, but the run ends at 2 s"):
        bench.run()


def test_a_frame_sent_after_the_last_tick_is_refused(bench, can_bus):
    bench.load("conv-100kw", pedals=PEDALS)
    can_bus.send("DRIVER_Pedals", at_s=2.0, AccelPedalPos=70.0)   # the last tick: sent
    can_bus.send("DRIVER_Pedals", at_s=5.0, AccelPedalPos=80.0)
    with pytest.raises(ValueError, match="DRIVER_Pedals at 5 s: the run ends at 2 s"):
        bench.run()


def test_a_frame_at_the_last_tick_is_sent(bench, can_bus):
    bench.load("conv-100kw", pedals=PEDALS)
    can_bus.send("DRIVER_Pedals", at_s=2.0, AccelPedalPos=70.0)
    assert can_bus.expect("DRIVER_Pedals", after_s=1.9, AccelPedalPos=70.0)[0] == pytest.approx(2.0)
