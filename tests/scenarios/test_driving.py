"""Scripted pedals and full cycles on the bench: pedal step, brake override, the BMS's limit, cycle times."""

from __future__ import annotations

import pytest

from hil.pytest_plugin import assert_within_ms

READY, DEGRADED = 1, 2
DIAG_BRAKE_OVERRIDE = 0x6000
DIAG_NO_PROPULSION_POWER = 0x0101


def test_pedal_step_reaches_the_engine_within_two_ticks(bench, can_bus):
    bench.load("conv-100kw", pedals=[(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 50.0, 0.0), (3.0, 50.0, 0.0)])
    t_pedal, _ = can_bus.expect("DRIVER_Pedals", after_s=0.5, AccelPedalPos=50.0)
    t_cmd, cmd = can_bus.expect("HVSC_EngineCmd", after_s=t_pedal, EngineTorqueReq=lambda v: v > 30.0)
    assert_within_ms(t_cmd, t_pedal, 10.0, "HVSC torque request")  # received next tick, answered at once
    t_eng = bench.run_until(lambda: bench.signal("ECM_Status.EngineTorque") > 30.0, timeout_s=2.0)
    assert_within_ms(t_eng, t_cmd, 10.0, "ECM torque")
    assert bench.signal("VDS_Status.VehicleSpeed", at_s=3.0) > bench.signal("VDS_Status.VehicleSpeed", at_s=1.5) > 0
    can_bus.assert_no_frame_rejected()


def test_brake_override_cuts_propulsion_torque(bench, can_bus):
    bench.load("conv-100kw", pedals=[(0.0, 40.0, 0.0), (1.5, 40.0, 0.0), (1.5, 40.0, 30.0), (2.5, 40.0, 30.0),
                                     (2.5, 40.0, 0.0), (3.5, 40.0, 0.0)])
    bench.advance(1.4)
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") > 20.0
    t_brake, _ = can_bus.expect("DRIVER_Pedals", after_s=1.0, BrakePedalPos=30.0)
    t_cut, _ = can_bus.expect("HVSC_EngineCmd", after_s=t_brake, within_ms=10, EngineTorqueReq=0.0)
    can_bus.expect("HVSC_Status", after_s=t_cut, within_ms=100, HvscState=DEGRADED, DiagCode=DIAG_BRAKE_OVERRIDE)
    bench.advance(2.4)
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") == 0.0          # held while the brake is on
    assert bench.signal("HVSC_BrakeCmd.FrictionBrakeReq") > 1000.0
    t_release, _ = can_bus.expect("DRIVER_Pedals", after_s=2.0, BrakePedalPos=0.0)
    can_bus.expect("HVSC_EngineCmd", after_s=t_release, within_ms=10, EngineTorqueReq=lambda v: v > 20.0)
    can_bus.expect("HVSC_Status", after_s=t_release, within_ms=100, HvscState=READY, DiagCode=0)


def test_bms_discharge_limit_cuts_motor_torque(bench, can_bus, faults):
    bench.load("bev", pedals=[(0.0, 60.0, 0.0), (3.0, 60.0, 0.0)])
    faults.add("stuck:BMS_Limits.DischargePowerLimit@1s+1s,value=0")
    bench.advance(0.9)
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq") > 50.0
    t_limit, _ = can_bus.expect("BMS_Limits", after_s=1.0, DischargePowerLimit=0.0)
    t_cut, _ = can_bus.expect("HVSC_MotorCmd", after_s=t_limit, within_ms=10, MotorTorqueReq=lambda v: v <= 0.0)
    can_bus.expect("HVSC_Status", after_s=t_cut, within_ms=100, HvscState=DEGRADED, DiagCode=DIAG_NO_PROPULSION_POWER)
    can_bus.expect("MCU_Status", after_s=t_cut, within_ms=50, MotorTorque=lambda v: v <= 0.0)
    t_back, _ = can_bus.expect("BMS_Limits", after_s=2.0, DischargePowerLimit=lambda v: v > 10.0)
    can_bus.expect("HVSC_MotorCmd", after_s=t_back, within_ms=10, MotorTorqueReq=lambda v: v > 50.0)


@pytest.mark.slow  # the whole HWFET over CAN
def test_every_message_keeps_its_cycle_time_over_a_full_cycle(bench, can_bus):
    if bench.realtime:
        pytest.skip("a full cycle in real time takes its 765 s of wall time")
    bench.load("glider", cycle="hwfet")
    periods = can_bus.assert_cycle_time(tolerance=0.1)
    sent = {"DRIVER_Pedals", "DRIVER_Status", "HVSC_MotorCmd", "HVSC_BrakeCmd", "HVSC_Status", "MCU_Status",
            "MCU_Limits", "VDS_Status", "VDS_Motion", "BENCH_Control"}
    assert sent <= set(periods)
    assert len(can_bus.frames("DRIVER_Pedals")) == 76500  # 765 s, every 10 ms from 8 ms on (the phase), none missing
    can_bus.assert_no_frame_rejected()


def test_a_spoofed_frame_with_the_right_counter_wins_its_tick(bench, can_bus):
    """A DRIVER_Pedals frame sent by name with the counter the driver is about to use: the HVSC takes
    its pedal, rejects the genuine frame as a repeated counter, and the next genuine frame wins again."""
    bench.load("conv-100kw", pedals=[(0.0, 0.0, 0.0), (2.0, 0.0, 0.0)])
    can_bus.send("DRIVER_Pedals", at_s=1.0, counter=100 % 16, AccelPedalPos=80.0)  # tick 100's counter
    t, _ = can_bus.expect("DRIVER_Pedals", after_s=0.5, AccelPedalPos=80.0)
    assert t == pytest.approx(1.0, abs=0.005)
    _, cmd = can_bus.expect("HVSC_EngineCmd", after_s=t, within_ms=10, EngineTorqueReq=lambda v: v > 50.0)
    can_bus.expect("HVSC_EngineCmd", after_s=t + 0.015, within_ms=10, EngineTorqueReq=0.0)
    # the genuine frame, at the HVSC, the TCM and the VDS (which reads the pedal for its brake fallback)
    assert bench.result.timing["frames_rejected"] == 3
    with pytest.raises(AssertionError, match=r"3 frame\(s\) rejected"):
        can_bus.assert_no_frame_rejected()
