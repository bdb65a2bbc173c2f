"""The electric machine: envelope, scaled loss map, efficiency, regen corner, power → torque, the MCU."""

import dataclasses
import math

import numpy as np
import pytest

from ecus.plant import motor as mot
from ecus.vehicles import catalog


@pytest.fixture(scope="module")
def bev():
    return catalog.params("bev").motor


@pytest.fixture(scope="module")
def uqm(bev):
    """The reference machine of docs/models.md §5: T_max = T_ref = 300 N·m, ω_max = ω_ref = 838 rad/s."""
    return dataclasses.replace(bev, torque_max_nm=300.0, power_max_kw=125.0)


def test_envelope_is_flat_then_constant_power_then_nothing(bev):
    assert bev.base_speed_rad_per_s == pytest.approx(97e3 / 310)
    assert bev.base_speed_rad_per_s * 60 / (2 * math.pi) == pytest.approx(3000, rel=0.005)  # "97 kW @ 3000 rpm"
    assert mot.torque_max_nm(bev, 0.0) == mot.torque_max_nm(bev, 300.0) == 310.0
    assert mot.torque_max_nm(bev, 600.0) * 600.0 == pytest.approx(97e3)
    assert mot.torque_max_nm(bev, -600.0) == mot.torque_max_nm(bev, 600.0)
    assert mot.torque_max_nm(bev, 838.0) > 0.0 and mot.torque_max_nm(bev, 839.0) == 0.0
    speeds = np.array([0.0, 200.0, 600.0, 900.0])
    assert mot.torque_max_curve_nm(bev, speeds) == pytest.approx([mot.torque_max_nm(bev, w) for w in speeds])


def test_loss_map_is_the_published_one_for_the_reference_machine(uqm):
    assert uqm.loss_scale == 1.0
    t, w = 150.0, 400.0
    expected = 0.12 * 300**2 * (t / 300) ** 2 + 0.01 * 838 * (w / 838) + 1.2e-5 * 838**3 * (w / 838) ** 3 + 600
    assert mot.loss_w(uqm, t, w) == pytest.approx(expected)
    assert mot.loss_w(uqm, -t, w) == mot.loss_w(uqm, t, w)
    assert mot.loss_w(uqm, 1e-9, 0.0) == pytest.approx(600.0)  # the inverter's C whenever it carries torque
    assert mot.loss_w(uqm, 0.0, w) == 0.0  # asked for zero torque the machine is off (docs/models.md §5 rev.)
    both = mot.loss_w(uqm, np.array([0.0, t]), np.array([w, w]))
    assert both[0] == 0.0 and both[1] == pytest.approx(expected)


def test_loss_map_scales_with_torque_max(uqm, bev):
    assert bev.loss_scale == pytest.approx(310 / 300)
    # same relative operating point (T/T_max, ω/ω_max) → losses × T_max/T_ref
    assert mot.loss_w(bev, 0.5 * 310, 400.0) == pytest.approx(310 / 300 * mot.loss_w(uqm, 0.5 * 300, 400.0))


def test_efficiency_both_ways_and_the_regen_corner(bev):
    t, w = 100.0, 300.0
    loss = mot.loss_w(bev, t, w)
    assert mot.efficiency(bev, t, w) == pytest.approx(t * w / (t * w + loss))
    assert mot.efficiency(bev, -t, w) == pytest.approx((-t * w + loss) / (-t * w))
    assert 0.9 < float(mot.efficiency(bev, t, w)) < 0.95
    # regen corner: at low speed the losses exceed the mechanical input, the machine draws from the bus
    assert mot.dc_power_w(bev, -100.0, 5.0) > 0.0 and mot.efficiency(bev, -100.0, 5.0) < 0.0
    assert np.isnan(mot.efficiency(bev, 0.0, 300.0))
    grid = mot.efficiency(bev, np.array([[50.0], [200.0]]), np.array([100.0, 500.0]))
    assert grid.shape == (2, 2) and np.all((grid > 0.5) & (grid < 1.0))


@pytest.mark.parametrize("w", [0.0, 20.0, 150.0, 313.0, 500.0, 800.0])
def test_power_to_torque_inverts_dc_power(bev, w):
    for budget in (10e3, 30e3, 80e3):
        t = mot.propel_torque_for_dc_nm(bev, w, budget)
        assert t > 0.0 and mot.dc_power_w(bev, t, w) == pytest.approx(budget)
        r = mot.regen_torque_for_dc_nm(bev, w, budget)
        if math.isfinite(r):
            assert mot.dc_power_w(bev, -r, w) == pytest.approx(-budget)
        else:  # the machine can never return that much at this speed
            a, b = mot.loss_w(bev, 1.0, w) - mot.loss_w(bev, 1e-12, w), mot.loss_w(bev, 1e-12, w)
            assert w * w < 4 * a * (b + budget)
    assert mot.propel_torque_for_dc_nm(bev, w, -600.0) == 0.0  # budget below standby: no propulsion


def test_torque_limits_within_envelope_and_dc_window(bev):
    assert mot.torque_limits_for_dc_nm(bev, 300.0, 1e6, 1e6) == (mot.torque_max_nm(bev, 300.0),) * 2
    propel, regen = mot.torque_limits_for_dc_nm(bev, 300.0, 20e3, 10e3)
    assert mot.dc_power_w(bev, propel, 300.0) == pytest.approx(20e3)
    assert mot.dc_power_w(bev, -regen, 300.0) == pytest.approx(-10e3)
    assert mot.torque_limits_for_dc_nm(bev, 300.0, 0.0, 0.0)[0] == 0.0


def test_step_books_energy_and_the_mcu_clips_to_the_envelope(bev):
    s = mot.step(bev, mot.MotorState(), 100.0, 300.0, True, 0.01)
    assert s.dc_w == pytest.approx(mot.dc_power_w(bev, 100.0, 300.0))
    assert s.mech_pos_j == pytest.approx(300.0) and s.loss_j == pytest.approx(0.01 * mot.loss_w(bev, 100.0, 300.0))
    s = mot.step(bev, s, -100.0, 300.0, True, 0.01)
    assert s.mech_neg_j == pytest.approx(-300.0) and s.dc_neg_j < 0.0
    assert mot.step(bev, mot.MotorState(), 0.0, 0.0, False, 0.01).loss_j == 0.0  # disabled: no standby loss
    assert mot.delivered_torque_nm(bev, 500.0, 600.0, True) == pytest.approx(97e3 / 600)
    assert mot.delivered_torque_nm(bev, -500.0, 100.0, True) == -310.0
    assert mot.delivered_torque_nm(bev, 100.0, 100.0, False) == 0.0

    ecu = mot.McuEcu(bev, 7.05, 0.32)
    kph = 50.0
    out = ecu.step(0.0, {"HVSC_MotorCmd": {"MotorTorqueReq": 400.0, "MotorEnable": 1},
                         "VDS_Status": {"VehicleSpeed": kph}})
    omega = kph / 3.6 / 0.32 * 7.05
    assert out["MCU_Status"]["MotorTorque"] == 310.0
    assert out["MCU_Status"]["MotorSpeed"] == pytest.approx(omega * 60 / (2 * math.pi))
    assert out["MCU_Status"]["MotorDcPower"] == pytest.approx(mot.dc_power_w(bev, 310.0, omega) / 1000)
    assert out["MCU_Limits"] == {"MotorTorqueMaxPropel": 310.0, "MotorTorqueMaxRegen": 310.0}


def test_mcu_books_power_where_the_torque_acts(bev):
    """With a lag, the DC power of tick k is that of the torque sent lag+1 ticks before, at the mean speed."""
    ecu = mot.McuEcu(bev, 7.05, 0.32, acting_lag_ticks=2)
    dc = []
    for k, torque in enumerate([100.0, 200.0, 50.0, 0.0, 0.0]):
        out = ecu.step(0.01 * k, {"HVSC_MotorCmd": {"MotorTorqueReq": torque, "MotorEnable": 1},
                                  "VDS_Status": {"VehicleSpeed": 36.0 + k}})
        dc.append(out["MCU_Status"]["MotorDcPower"] * 1000)
    omega = lambda kph: kph / 3.6 / 0.32 * 7.05  # noqa: E731
    assert dc[3] == pytest.approx(mot.dc_power_w(bev, 100.0, 0.5 * (omega(39.0) + omega(38.0))))
    assert dc[4] == pytest.approx(mot.dc_power_w(bev, 200.0, 0.5 * (omega(40.0) + omega(39.0))))
    assert ecu.torque_nm == 0.0


@pytest.mark.parametrize("field,value,fragment", [
    ("torque_max_nm", 0.0, "torque_max_nm: expected a value > 0"),
    ("power_max_kw", 400.0, "exceeds speed_max_rad_per_s"),
    ("continuous_power_kw", 120.0, "continuous_power_kw: expected a value <= 97"),
    ("loss_k_c", -1.0, "loss_k_c: expected a value >= 0"),
])
def test_bad_parameters_name_the_field(bev, field, value, fragment):
    with pytest.raises(ValueError, match=fragment):
        dataclasses.replace(bev, **{field: value})
