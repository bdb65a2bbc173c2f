"""HVSC of the electric car: pedal → torque within MCU and BMS frames, regen first, friction the rest."""

import pytest

from ecus.hvsc.electric import DEGRADED, DIAG_NO_PROPULSION_POWER, ElectricHvsc, ElectricHvscParams, regen_share
from ecus.hvsc.wheel_torque import READY
from ecus.plant import motor as mot
from ecus.vehicles import catalog

RATIO, R = 7.05, 0.32


@pytest.fixture
def hvsc():
    p = catalog.params("bev")
    return ElectricHvsc(p.hvsc, p.brakes, p.glider.mass_kg, p.motor, RATIO, R, p.accessory_w)


def rx(app=0.0, bpp=0.0, kph=50.0, discharge_kw=218.0, charge_kw=218.0, propel_nm=310.0, regen_nm=310.0):
    omega = kph / 3.6 / R * RATIO
    return {"DRIVER_Pedals": {"AccelPedalPos": app, "BrakePedalPos": bpp},
            "MCU_Limits": {"MotorTorqueMaxPropel": propel_nm, "MotorTorqueMaxRegen": regen_nm},
            "MCU_Status": {"MotorSpeed": omega * 60 / (2 * 3.141592653589793)},
            "BMS_Limits": {"DischargePowerLimit": discharge_kw, "ChargePowerLimit": charge_kw},
            "VDS_Status": {"VehicleSpeed": kph}}


def test_pedal_scales_the_torque_available(hvsc):
    out = hvsc.step(0.0, rx(app=50.0))
    assert out["HVSC_MotorCmd"] == {"MotorEnable": 1, "MotorTorqueReq": 155.0}
    assert out["HVSC_BrakeCmd"]["FrictionBrakeReq"] == 0.0
    assert hvsc.step(0.0, rx(app=100.0, propel_nm=200.0))["HVSC_MotorCmd"]["MotorTorqueReq"] == 200.0


def test_bms_discharge_limit_limits_torque(hvsc):
    kph = 80.0
    omega = kph / 3.6 / R * RATIO
    torque = hvsc.step(0.0, rx(app=100.0, kph=kph, discharge_kw=20.0))["HVSC_MotorCmd"]["MotorTorqueReq"]
    assert torque < 310.0
    assert mot.dc_power_w(hvsc.motor, torque, omega) + 600.0 == pytest.approx(20e3)  # motor + DC/DC = the limit
    assert hvsc.step(0.0, rx(app=100.0, discharge_kw=0.0))["HVSC_MotorCmd"]["MotorTorqueReq"] == 0.0


def test_empty_battery_inhibits_propulsion_and_says_so(hvsc):
    out = hvsc.step(0.0, rx(app=100.0, discharge_kw=0.0))
    assert out["HVSC_Status"] == {"HvscState": DEGRADED, "DiagCode": DIAG_NO_PROPULSION_POWER}
    assert hvsc.step(0.0, rx(app=100.0))["HVSC_Status"] == {"HvscState": READY, "DiagCode": 0}


def test_braking_is_regen_first_up_to_the_fraction_then_friction(hvsc):
    out = hvsc.step(0.0, rx(bpp=10.0))
    demand = 0.10 * 0.9 * 9.81 * 2000
    regen_nm = -out["HVSC_MotorCmd"]["MotorTorqueReq"]
    assert regen_nm * RATIO / R == pytest.approx(0.85 * demand)
    assert out["HVSC_BrakeCmd"]["FrictionBrakeReq"] == pytest.approx(0.15 * demand)
    assert out["HVSC_BrakeCmd"]["BrakeLightReq"] == 1


def test_regen_is_capped_by_mcu_and_bms_and_friction_takes_the_rest(hvsc):
    demand = 0.5 * 0.9 * 9.81 * 2000
    out = hvsc.step(0.0, rx(bpp=50.0, regen_nm=100.0))
    assert out["HVSC_MotorCmd"]["MotorTorqueReq"] == -100.0
    assert out["HVSC_BrakeCmd"]["FrictionBrakeReq"] == pytest.approx(demand - 100.0 * RATIO / R)
    full = hvsc.step(0.0, rx(bpp=50.0, kph=80.0, charge_kw=0.0))  # top of the SOC window
    omega = 80.0 / 3.6 / R * RATIO
    regen = -full["HVSC_MotorCmd"]["MotorTorqueReq"]
    assert mot.dc_power_w(hvsc.motor, -regen, omega) == pytest.approx(-600.0)  # only what the DC/DC takes


def test_low_speed_cut_off():
    p = ElectricHvscParams(regen_fraction=0.85, regen_cutoff_kph=3.0, regen_full_kph=8.0)
    assert [regen_share(p, v) for v in (0.0, 3.0, 5.5, 8.0, 50.0)] == pytest.approx([0, 0, 0.425, 0.85, 0.85])


def test_at_rest_friction_holds_the_car(hvsc):
    out = hvsc.step(0.0, rx(bpp=20.0, kph=0.0))
    assert out["HVSC_MotorCmd"]["MotorTorqueReq"] == 0.0
    assert out["HVSC_BrakeCmd"]["FrictionBrakeReq"] == pytest.approx(0.2 * 0.9 * 9.81 * 2000)


def test_bad_parameters():
    with pytest.raises(ValueError, match="regen_fraction: expected a value <= 1"):
        ElectricHvscParams(regen_fraction=1.5)
    with pytest.raises(ValueError, match="regen_full_kph: expected a value >= 3"):
        ElectricHvscParams(regen_cutoff_kph=3.0, regen_full_kph=2.0)
