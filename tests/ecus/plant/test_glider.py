"""Road load, the backward table convention, and the forward body step."""

import dataclasses
import math

import numpy as np
import pytest

from ecus.plant.glider import (GliderParams, GliderState, interval_power, launch_power_kw, resistance_force_n,
                               steady_power_kw, step, traction_limit_n, wheel_energy)

BASE = GliderParams(mass_kg=1500.0, gvwr_kg=2000.0, cda_m2=0.75, crr=0.009, f_rot=1.04, wheel_radius_m=0.32)


def test_resistance_is_rolling_plus_aero_on_the_flat():
    v = 20.0
    expected = 0.009 * 1500 * 9.81 + 0.5 * 1.2 * 0.75 * v * v
    assert resistance_force_n(BASE, v) == pytest.approx(expected)


def test_grade_adds_weight_component():
    flat = resistance_force_n(BASE, 10.0, 0.0)
    hill = resistance_force_n(BASE, 10.0, 0.06)
    alpha = np.arctan(0.06)
    assert hill - flat == pytest.approx(1500 * 9.81 * (np.sin(alpha) + 0.009 * (np.cos(alpha) - 1)))


def test_vectorised_over_arrays():
    v = np.array([0.0, 10.0, 20.0])
    assert resistance_force_n(BASE, v).shape == (3,)


def test_interval_convention_uses_mean_speed_and_finite_difference():
    dt, v_mean, force, power = interval_power(BASE, [0, 1], [0.0, 2.0], [0, 0])
    assert v_mean[0] == 1.0 and dt[0] == 1.0
    assert force[0] == pytest.approx(1.04 * 1500 * 2.0 + 0.009 * 1500 * 9.81 + 0.5 * 1.2 * 0.75 * 1.0)
    assert power[0] == pytest.approx(force[0] * 1.0)


def test_wheel_energy_of_a_constant_speed_trace_is_all_road_load():
    t = np.arange(0, 101.0)
    v = np.full_like(t, 15.0)
    row = wheel_energy(BASE, t, v, np.zeros_like(t))
    assert row["braking_wh_per_km"] == 0.0
    assert row["net_tractive_wh_per_km"] == pytest.approx(float(resistance_force_n(BASE, 15.0)) / 3.6)
    assert row["idle_pct"] == 0.0


def test_idle_share_counts_intervals_at_rest_at_both_ends():
    row = wheel_energy(BASE, [0, 1, 2, 3, 4], [0, 0, 1, 0, 0], [0] * 5)
    assert row["idle_pct"] == pytest.approx(50.0)


def test_steady_power_and_launch_power():
    assert steady_power_kw(BASE, 20.0, 0.0, 1500.0) == pytest.approx(float(resistance_force_n(BASE, 20.0)) * 20 / 1000)
    slow, fast = launch_power_kw(BASE, 11.0, 26.8224, 1500.0), launch_power_kw(BASE, 8.0, 26.8224, 1500.0)
    v, t_m = 26.8224, 11.0  # analytic mean power of V·(t/t_m)^0.6: ∫v dt = V·t_m/1.6, ∫v³ dt = V³·t_m/2.8
    analytic_j = 0.5 * 1.04 * 1500 * v ** 2 + 0.009 * 1500 * 9.81 * v * t_m / 1.6 + 0.5 * 1.2 * 0.75 * v ** 3 * t_m / 2.8
    assert slow == pytest.approx(analytic_j / t_m / 1000, rel=0.01)
    assert fast > slow


def test_step_integrates_newton_and_accumulates_wheel_energy():
    s = step(BASE, GliderState(speed_m_per_s=10.0), 1000.0, 0.0, 0.0, 0.01)
    a = (1000.0 - float(resistance_force_n(BASE, 10.0))) / (1.04 * 1500)
    assert s.speed_m_per_s == pytest.approx(10.0 + a * 0.01)
    assert s.wheel_pos_j == pytest.approx(1000.0 * 0.5 * (10.0 + s.speed_m_per_s) * 0.01)
    assert s.wheel_neg_j == 0.0


def test_brake_stops_but_never_reverses_and_holds_at_rest():
    s = step(BASE, GliderState(speed_m_per_s=0.05), 0.0, 20000.0, 0.0, 0.01)
    assert s.speed_m_per_s == 0.0
    assert s.brake_j == pytest.approx(0.5 * 1.04 * 1500 * 0.05 ** 2 - 0.009 * 1500 * 9.81 * 0.025 * 0.01, rel=0.05)
    held = step(BASE, s, 500.0, 2000.0, 0.0, 0.01)
    assert held.speed_m_per_s == 0.0 and held.distance_m == s.distance_m


def test_drive_force_above_rolling_resistance_launches_from_rest():
    s = step(BASE, GliderState(), 1000.0, 0.0, 0.0, 0.01)
    assert s.speed_m_per_s > 0.0


def test_energy_balance_of_a_forward_launch_and_stop():
    s = GliderState()
    for k in range(1000):
        s = step(BASE, s, 2000.0 if k < 500 else 0.0, 0.0 if k < 500 else 3000.0, 0.0, 0.01)
    road_j = s.wheel_pos_j + s.wheel_neg_j  # kinetic energy is back to zero: net = road load work
    assert s.speed_m_per_s == 0.0
    assert road_j > 0.0
    assert -s.wheel_neg_j == pytest.approx(s.brake_j, rel=1e-9)


@pytest.mark.parametrize("field,value", [("mass_kg", -1.0), ("cda_m2", 0.0), ("f_rot", 0.5), ("crr", -0.1)])
def test_params_reject_out_of_range(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(BASE, **{field: value})


def test_traction_limit_is_mu_times_the_driven_axles_weight():
    assert traction_limit_n(BASE) == math.inf  # no tyre_mu stated: the tyres never limit
    fwd = dataclasses.replace(BASE, tyre_mu=0.9, driven_axle_share=0.6)
    assert traction_limit_n(fwd) == pytest.approx(0.9 * 0.6 * 1500 * 9.81)  # 7.9 kN, docs/models.md §10
    with pytest.raises(ValueError, match="tyre_mu"):
        dataclasses.replace(BASE, tyre_mu=-0.5)
    with pytest.raises(ValueError, match="driven_axle_share"):
        dataclasses.replace(BASE, tyre_mu=0.9, driven_axle_share=1.5)
