"""The engine: WOT curve, bmep efficiency, fuel models, idle rate, calibration, validation."""

import dataclasses
import math

import pytest

from ecus.plant import engine as eng
from ecus.vehicles import catalog

RPM = 2 * math.pi / 60


@pytest.fixture(scope="module")
def si():
    return catalog.params("conv-100kw").engine


@pytest.fixture(scope="module")
def si_raw(si):
    return dataclasses.replace(si, calibration="none")


def test_wot_curve_hits_the_stated_points(si):
    assert eng.wot_torque_nm(si, 800 * RPM) == pytest.approx(0.6 * 170)
    assert eng.wot_torque_nm(si, 3800 * RPM) == pytest.approx(170)
    assert eng.wot_torque_nm(si, 6000 * RPM) * 6000 * RPM == pytest.approx(100e3)
    assert eng.wot_torque_nm(si, 6500 * RPM) * 6500 * RPM == pytest.approx(100e3)
    assert eng.wot_torque_nm(si, 6600 * RPM) == 0.0
    assert eng.wot_torque_nm(si, 2300 * RPM) == pytest.approx(170 * (0.6 + 0.4 * 0.5))


def test_scaling_scales_torque_power_and_displacement_not_speeds(si):
    small = dataclasses.replace(si, scale=0.84)
    assert eng.wot_torque_nm(small, 3800 * RPM) == pytest.approx(0.84 * 170)
    assert small.displacement_scaled_l == pytest.approx(0.84 * 1.8)
    assert small.redline_rad_per_s == si.redline_rad_per_s


def test_bmep_and_efficiency_as_published(si_raw):
    assert eng.bmep_kpa(si_raw, 100.0) == pytest.approx(4 * math.pi * 100 / 1.8)
    t = 50.0
    bmep = eng.bmep_kpa(si_raw, t)
    assert eng.efficiency(si_raw, t, 2000 * RPM) == pytest.approx(0.4 * bmep / (bmep + 145))
    assert eng.efficiency(si_raw, 160.0, 3000 * RPM) == 0.35  # above the bmep of peak efficiency


def test_idle_rate_is_the_studys_scaled_with_displacement(si, si_raw):
    for p in (si, si_raw, dataclasses.replace(si, fuel="B20", scale=2.0 / 1.8)):
        watts = eng.fuel_power_w(p, 5.0, 800 * RPM, near_zero=True)
        assert watts == pytest.approx(0.15 * p.displacement_scaled_l / 1.512 * 11.44 * 3600)
    assert eng.fuel_rate_g_per_s(si, eng.idle_fuel_w(si)) == pytest.approx(0.15 * 1.8 / 1.512)


def test_power_loss_fuel_polynomial():
    p = catalog.params("conv-100kw-pl").engine
    w = 3000 * RPM
    kw = 100.0 * w / 1000
    assert eng.fuel_power_w(p, 100.0, w, near_zero=False) == pytest.approx(1000 * (kw + 5.4 + 1.5 * kw + 0.006 * kw * kw))


def test_calibrated_efficiency_is_a_function_of_bmep_only(si):
    for torque in (5.0, 40.0, 120.0, 165.0):
        etas = {eng.efficiency(si, torque, rpm * RPM) for rpm in (1000.0, 2500.0, 4000.0, 6000.0)}
        assert len(etas) == 1, torque


def test_calibration_form(si_raw):
    cal = eng.EngineCalibration(fmep_offset_kpa=80.0, derate_bmep_start=0.9, derate_at_peak_bmep=0.3)
    w = 2000 * RPM
    bmep = eng.bmep_kpa(si_raw, 20.0)  # part load: Willans with the offset faded by bmep / 1000 kPa
    assert eng.efficiency(si_raw, 20.0, w, cal) == pytest.approx(0.4 * bmep / (bmep + 145.0 + 80.0 * (1 - bmep / 1000)))
    t_peak_eff = 1000.0 * 1.8 / (4 * math.pi)    # the stated peak efficiency survives the calibration
    assert eng.efficiency(si_raw, t_peak_eff, w, cal) == 0.35
    t_pk = si_raw.peak_torque_nm
    assert eng.efficiency(si_raw, t_pk, w, cal) == pytest.approx(0.35 / 1.3)   # x1.3 fuel at peak-torque bmep
    assert eng.efficiency(si_raw, 0.95 * t_pk, w, cal) == pytest.approx(0.35 / 1.15)
    assert eng.efficiency(si_raw, 20.0, w, eng.CALIBRATIONS["none"]) == eng.efficiency(si_raw, 20.0, w)


def test_every_family_calibration_is_bounded_and_keeps_its_peak_efficiency():
    for name, cal in eng.CALIBRATIONS.items():
        assert 0.0 <= cal.derate_at_peak_bmep <= 0.3, name   # lambda >= 0.77
    for car in ("conv-100kw", "diesel-78kw"):
        e = catalog.params(car).engine
        t = e.bmep_peak_eff_kpa * e.displacement_scaled_l / (4 * math.pi)
        assert eng.efficiency(e, t, 2000 * RPM) == e.peak_eff, car


@pytest.mark.parametrize("field,value,match", [
    ("displacement_l", -1.8, "displacement_l: expected a value > 0"),
    ("fuel", "E99", "fuel: expected one of E10, E85, B20"),
    ("model", "rotary", "model: expected one of power_loss, torque_speed"),
    ("calibration", "magic", "calibration: expected one of none, e10_si, b20_cidi"),
    ("peak_torque_rpm", 700.0, "idle_rpm < peak_torque_rpm"),
])
def test_params_reject_bad_values(si, field, value, match):
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(si, **{field: value})


def test_ecu_delivers_within_wot_and_burns_idle_fuel_at_zero_request(si):
    ecu = eng.EngineEcu(si, accessory_w=600.0)
    rx = {"HVSC_EngineCmd": {"EngineTorqueReq": 500.0, "EngineOnReq": 1}, "TCM_Status": {"InputSpeed": 3000.0},
          "VDS_Status": {"VehicleSpeed": 30.0}}
    out = ecu.step(0.0, rx)
    w = 3000 * RPM
    assert out["ECM_Status"]["EngineTorque"] == pytest.approx(eng.wot_torque_nm(si, w) - 600.0 / w)
    assert out["ECM_Limits"]["EngineTorqueMax"] == pytest.approx(out["ECM_Status"]["EngineTorque"])
    rx["HVSC_EngineCmd"]["EngineTorqueReq"] = 0.0
    rx["TCM_Status"]["InputSpeed"] = 0.0
    out = ecu.step(0.01, rx)
    assert out["ECM_Status"]["EngineSpeed"] == pytest.approx(800.0)  # never below idle while on
    assert out["ECM_Fuel"]["FuelPower"] * 1000 == pytest.approx(eng.idle_fuel_w(si))
    assert ecu.state.decel_s == pytest.approx(0.01)
