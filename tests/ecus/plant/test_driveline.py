"""Driveline losses act against the power flow and never flip the sign of the torque."""

import math

import pytest

from ecus.plant.driveline import DrivelineParams, output_torque_nm

RPM = 2 * math.pi / 60
TS = DrivelineParams("torque_speed")
PL = DrivelineParams("power_loss")


def test_torque_speed_loss_formula():
    loss = 8 + 10 * 100 / 200 + 4 * (3000 - 2000) / 2000
    assert output_torque_nm(TS, 100.0, 3000 * RPM) == pytest.approx(100.0 - loss)
    assert output_torque_nm(TS, -100.0, 3000 * RPM) == pytest.approx(-100.0 + loss)


@pytest.mark.parametrize("params", [TS, PL])
def test_small_torque_never_changes_sign(params):
    assert output_torque_nm(params, 3.0, 1000 * RPM) == 0.0
    assert output_torque_nm(params, -3.0, 1000 * RPM) == 0.0
    assert output_torque_nm(params, 0.0, 1000 * RPM) == 0.0


def test_power_loss_formula():
    w = 2500 * RPM
    p_kw = 150.0 * w / 1000
    loss = 0.6 + 0.007 * p_kw + 0.00037 * p_kw ** 2
    assert output_torque_nm(PL, 150.0, w) * w / 1000 == pytest.approx(p_kw - loss)


def test_unknown_model():
    with pytest.raises(ValueError, match="model: expected one of"):
        DrivelineParams("hydraulic")
