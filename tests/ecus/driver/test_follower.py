"""The PID cycle follower."""

from types import SimpleNamespace

import numpy as np
import pytest

from ecus.driver.follower import CycleFollower, DriverParams, PidState, pid_step


def cycle(t, v):
    return SimpleNamespace(time_s=np.asarray(t, float), speed_m_per_s=np.asarray(v, float))


def test_pid_output_is_saturated_and_signed():
    p = DriverParams()
    u, _ = pid_step(p, PidState(), 1.0, 0.0, 0.01)
    assert u == 100.0
    u, _ = pid_step(p, PidState(), -1.0, 0.0, 0.01)
    assert u == -100.0


def test_anti_windup_stops_integrating_into_saturation():
    p = DriverParams()
    s = PidState()
    for _ in range(1000):
        _, s = pid_step(p, s, 2.0, 0.0, 0.01)
    assert s.integral == 0.0  # saturated from the first step: nothing wound up
    _, s2 = pid_step(p, PidState(), 0.01, 0.0, 0.01)
    assert s2.integral == pytest.approx(10.0 * 0.01 * 0.01)


def test_cycle_speed_interpolates_and_holds_the_end():
    d = CycleFollower(DriverParams(), cycle([0, 1, 2], [0.0, 2.0, 4.0]))
    assert d.cycle_speed(0.5) == pytest.approx(1.0)
    assert d.cycle_speed(1.25) == pytest.approx(2.5)
    assert d.cycle_speed(5.0) == 4.0


def test_pedals_from_speed_error():
    d = CycleFollower(DriverParams(), cycle([0, 10], [10.0, 10.0]))
    out = d.step(0.0, {"VDS_Status": {"VehicleSpeed": 0.0}})
    assert out["DRIVER_Pedals"]["AccelPedalPos"] == 100.0 and out["DRIVER_Pedals"]["BrakePedalPos"] == 0.0
    out = d.step(0.01, {"VDS_Status": {"VehicleSpeed": 72.0}})  # 20 m/s, cycle 10 m/s
    assert out["DRIVER_Pedals"]["AccelPedalPos"] == 0.0 and out["DRIVER_Pedals"]["BrakePedalPos"] > 0.0
    assert out["DRIVER_Status"]["TargetSpeed"] == pytest.approx(36.0)


def test_feedforward_acts_on_the_cycle_acceleration_ahead():
    p = DriverParams(kp=0.0, ki=0.0, kd=0.0, feedforward_pct_per_m_per_s2=10.0, preview_s=1.0)
    d = CycleFollower(p, cycle([0, 1, 2], [0.0, 0.0, 2.0]))
    out = d.step(1.0, {"VDS_Status": {"VehicleSpeed": 0.0}})
    assert out["DRIVER_Pedals"]["AccelPedalPos"] == pytest.approx(20.0)
