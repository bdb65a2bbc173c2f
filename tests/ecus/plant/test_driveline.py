"""Driveline losses act against the power flow and never flip the sign of the torque."""

import math

import pytest

from ecus.plant.driveline import DrivelineParams, output_torque_nm

RPM = 2 * math.pi / 60
TS = DrivelineParams("torque_speed")
TS_IN = DrivelineParams("torque_speed", ts_loss_side="input")
PL = DrivelineParams("power_loss")
RATIO = 1.91 * 3.87


def _loss_at_wheel(t_wheel_nm: float, wheel_rpm: float) -> float:
    return 8 + 10 * abs(t_wheel_nm) / 200 + 4 * (wheel_rpm - 2000) / 2000


def test_output_side_loss_is_eq_3_17_of_the_wheel_torque_and_speed():
    w_in = 3000 * RPM
    wheel_rpm = 3000 / RATIO
    out = output_torque_nm(TS, 100.0, w_in, RATIO)
    assert out == pytest.approx(100.0 * RATIO - _loss_at_wheel(out, wheel_rpm))
    assert 0.0 < 100.0 * RATIO - out < 0.06 * 100.0 * RATIO  # about 5 % of the wheel torque


def test_output_side_braking_the_wheels_supply_the_loss():
    w_in = 3000 * RPM
    out = output_torque_nm(TS, -100.0, w_in, RATIO)
    assert out == pytest.approx(-100.0 * RATIO - _loss_at_wheel(out, 3000 / RATIO))
    assert out < -100.0 * RATIO


def test_input_side_reading_kept():
    loss = 8 + 10 * 100 / 200 + 4 * (3000 - 2000) / 2000
    assert output_torque_nm(TS_IN, 100.0, 3000 * RPM, RATIO) == pytest.approx((100.0 - loss) * RATIO)
    assert output_torque_nm(TS_IN, -100.0, 3000 * RPM, RATIO) == pytest.approx((-100.0 + loss) * RATIO)


def test_input_side_loses_more_than_output_side_at_part_load():
    for t_in in (20.0, 50.0, 100.0):
        w = 2000 * RPM
        assert output_torque_nm(TS_IN, t_in, w, RATIO) < output_torque_nm(TS, t_in, w, RATIO)


@pytest.mark.parametrize("params", [TS, TS_IN, PL])
def test_small_torque_never_changes_sign(params):
    assert output_torque_nm(params, 0.3 if params is TS else 3.0, 1000 * RPM, 1.0) == 0.0
    assert output_torque_nm(params, 0.0, 1000 * RPM, RATIO) == 0.0
    if params is not TS:
        assert output_torque_nm(params, -3.0, 1000 * RPM, 1.0) == 0.0


def test_power_loss_formula():
    w = 2500 * RPM
    p_kw = 150.0 * w / 1000
    loss = 0.6 + 0.007 * p_kw + 0.00037 * p_kw ** 2
    assert output_torque_nm(PL, 150.0, w, 2.0) * w / 2.0 / 1000 == pytest.approx(p_kw - loss)


def test_unknown_model_and_side():
    with pytest.raises(ValueError, match="model: expected one of"):
        DrivelineParams("hydraulic")
    with pytest.raises(ValueError, match="ts_loss_side: expected one of"):
        DrivelineParams("torque_speed", ts_loss_side="middle")
