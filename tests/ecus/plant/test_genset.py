"""The genset: shaft limits, electrical output, the best-efficiency operating line, the GCU's bookkeeping."""

import dataclasses

import pytest

from ecus.plant import engine as eng
from ecus.plant import genset as gs
from ecus.plant import motor as mot
from ecus.vehicles import catalog

P = catalog.params("series-base")
E, G = P.engine, P.generator


def test_shaft_limit_is_the_smaller_of_wot_and_the_generator():
    assert gs.shaft_torque_max_nm(E, G, 300.0) == pytest.approx(min(eng.wot_torque_nm(E, 300.0), 240.0))
    assert gs.shaft_torque_max_nm(E, G, 600.0) == pytest.approx(min(eng.wot_torque_nm(E, 600.0), 75e3 / 600.0))
    assert gs.speed_range_rad_per_s(E, G) == pytest.approx((E.idle_rad_per_s, E.redline_rad_per_s))


def test_torque_for_power_inverts_the_electrical_output():
    for power, w in ((10e3, 250.0), (35e3, 400.0)):
        t = gs.torque_for_power_nm(G, power, w)
        assert gs.electric_power_w(G, t, w) == pytest.approx(power)
    assert gs.torque_for_power_nm(G, 1e9, 100.0) == float("inf")


@pytest.mark.parametrize("calibration", ["none", "e10_si"])
def test_operating_line_is_the_best_of_the_models(calibration):
    e = dataclasses.replace(E, calibration=calibration)
    line = gs.operating_line(e, G)
    best = line.best
    p, w, t = line.power_w[best], line.speed_rad_per_s[best], line.torque_nm[best]
    eff = line.efficiency[best]
    assert eff == pytest.approx(gs.electric_power_w(G, t, w) / eng.fuel_power_w(e, t, w, False))
    assert eff == max(line.efficiency)
    # no point of a fine grid within the continuous rating beats it by more than the grids' step
    for w2 in (150.0, 250.0, 350.0, 450.0, 550.0, 650.0):
        for frac in (0.3, 0.5, 0.7, 0.9, 1.0):
            t2 = frac * min(gs.shaft_torque_max_nm(e, G, w2), 41e3 / w2)
            e2 = gs.electric_power_w(G, t2, w2) / eng.fuel_power_w(e, t2, w2, False)
            assert e2 <= eff + 0.002
    assert line.max_power_w < 41e3 and all(a < b for a, b in zip(line.power_w, line.power_w[1:]))
    assert 0.30 < eff < e.peak_eff


def test_operating_line_point_interpolates():
    line = gs.operating_line(E, G)
    w, t = line.point(line.power_w[10])
    assert (w, t) == pytest.approx((line.speed_rad_per_s[10], line.torque_nm[10]))
    assert line.point(1e9) == pytest.approx((line.speed_rad_per_s[-1], line.torque_nm[-1]))


def test_step_books_fuel_shaft_loss_and_output_on_one_shaft():
    s = gs.GensetState()
    for _ in range(100):
        s = gs.step(E, G, s, True, 300.0, -120.0, 0.01)
    assert s.on and s.starts == 1 and s.on_s == pytest.approx(1.0)
    assert s.torque_nm == 120.0 and s.speed_rad_per_s == 300.0
    assert s.fuel_j == pytest.approx(eng.fuel_power_w(E, 120.0, 300.0, False))
    assert s.shaft_j == pytest.approx(36e3)
    assert s.shaft_j - s.gen_loss_j == pytest.approx(-s.dc_j)
    assert s.gen_loss_j == pytest.approx(mot.loss_w(G, 120.0, 300.0))
    off = gs.step(E, G, s, False, 300.0, -120.0, 0.01)
    assert (off.fuel_w, off.dc_w, off.speed_rad_per_s) == (0.0, 0.0, 0.0) and off.fuel_j == s.fuel_j


def test_step_limits_the_request_to_the_shaft():
    s = gs.step(E, G, gs.GensetState(), True, 5000.0, -500.0, 0.01)
    assert s.speed_rad_per_s == pytest.approx(E.redline_rad_per_s)
    assert s.torque_nm == pytest.approx(gs.shaft_torque_max_nm(E, G, E.redline_rad_per_s))
    assert gs.step(E, G, gs.GensetState(), True, 10.0, 50.0, 0.01).speed_rad_per_s == pytest.approx(E.idle_rad_per_s)


def test_gcu_reports_on_its_frames():
    gcu = gs.GcuEcu(E, G)
    rx = {"HVSC_EngineCmd": {"EngineOnReq": 1, "EngineSpeedReq": 3000.0},
          "HVSC_GenCmd": {"GenTorqueReq": -100.0, "GenControlMode": gs.MODE_TORQUE}}
    out = gcu.step(0.0, rx)
    assert out["GCU_Status"]["GenTorque"] == -100.0
    assert out["GCU_Status"]["GenSpeed"] == pytest.approx(3000.0)
    assert out["GCU_Power"]["GenDcPower"] == pytest.approx(gcu.state.dc_w / 1000.0) and gcu.state.dc_w < -25e3
    assert out["GCU_Fuel"]["GensetState"] == gs.RUNNING and out["GCU_Fuel"]["GensetFuelRate"] > 0.0
    rx["HVSC_GenCmd"]["GenControlMode"] = gs.MODE_OFF   # engine on, generator idle: idle fuel, standby loss
    out = gcu.step(0.01, rx)
    assert out["GCU_Status"]["GenTorque"] == 0.0 and gcu.state.fuel_w == pytest.approx(eng.idle_fuel_w(E))
    rx["HVSC_EngineCmd"]["EngineOnReq"] = 0
    out = gcu.step(0.02, rx)
    assert out["GCU_Fuel"] == {"GensetFuelRate": 0.0, "GensetState": gs.OFF} and out["GCU_Power"]["GenDcPower"] == 0.0
