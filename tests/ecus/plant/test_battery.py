"""The battery: sizing from mass, internal-resistance current, SOC, limits and window, the BMS."""

import dataclasses
import math

import numpy as np
import pytest

from ecus.plant import battery as bat
from ecus.vehicles import catalog


@pytest.fixture(scope="module")
def pack():
    return catalog.params("bev").battery


def test_sizing_from_mass_by_class():
    assert bat.sized_from_mass("energy", 540.0) == pytest.approx((64.8e3, 216e3))
    assert bat.sized_from_mass("power", 95.0) == pytest.approx((7125.0, 114e3))  # series-phev: 7.1 kWh, 114 kW


def test_bev_pack_is_the_vehicle_tables(pack):
    assert bat.energy_wh(pack) == 65.5e3 and bat.peak_power_w(pack) == 218e3
    sized_wh, sized_w = bat.sized_from_mass(pack.battery_class, pack.cell_mass_kg)
    assert sized_wh == pytest.approx(bat.energy_wh(pack), rel=0.015)  # 540 kg of cells: within 1.1 %
    assert sized_w == pytest.approx(bat.peak_power_w(pack), rel=0.015)
    assert 1.15 <= pack.ess_mass_kg / pack.cell_mass_kg <= 1.2
    assert bat.usable_energy_wh(pack) == pytest.approx(55.7e3, rel=0.001)
    assert bat.r_int_ohm(pack) == pytest.approx(1.2 / 65.5)
    unrated = dataclasses.replace(pack, energy_kwh=None, power_kw=None)
    assert bat.energy_wh(unrated) == pytest.approx(64.8e3) and bat.peak_power_w(unrated) == pytest.approx(216e3)


def test_current_solves_the_quadratic(pack):
    r = bat.r_int_ohm(pack)
    for p_w in (-50e3, 0.0, 10e3, 218e3):
        i = bat.current_a(350.0, r, p_w)
        assert i == pytest.approx((350 - math.sqrt(350**2 - 4 * r * p_w)) / (2 * r), abs=1e-9)
        assert (350 - i * r) * i == pytest.approx(p_w, abs=1e-6)  # terminal power
    assert bat.current_a(350.0, r, np.array([0.0, 10e3])) == pytest.approx([0.0, bat.current_a(350.0, r, 10e3)])
    assert bat.max_terminal_power_w(pack) == pytest.approx(350**2 / (4 * r))


def test_step_conserves_energy_and_moves_soc(pack):
    s0 = bat.BatteryState(soc=0.5)
    limits = bat.power_limits_w(pack, 0.5)
    s = bat.step(pack, s0, 50e3, limits, 10.0)
    assert s.internal_j == pytest.approx(s.loss_j + s.terminal_j)
    assert s.loss_j == pytest.approx(s.current_a**2 * bat.r_int_ohm(pack) * 10.0)
    assert s.soc == pytest.approx(0.5 - s.internal_j / (65.5e3 * 3600))
    assert s.voltage_v < 350.0 and s.over_limit_j == 0.0
    charged = bat.step(pack, s0, -50e3, limits, 10.0)
    assert charged.soc > 0.5 and charged.voltage_v > 350.0 and charged.terminal_j < charged.internal_j < 0.0


def test_limits_are_the_peak_inside_the_window_and_zero_at_its_ends(pack):
    assert bat.power_limits_w(pack, 0.5) == (218e3, 218e3)
    assert bat.power_limits_w(pack, 0.10) == (0.0, 218e3)   # bottom: no discharge
    assert bat.power_limits_w(pack, 0.95) == (218e3, 0.0)   # top: no charge
    derated = dataclasses.replace(pack, discharge_limit_kw=30.0, charge_limit_kw=500.0)
    assert bat.power_limits_w(derated, 0.5) == (30e3, 218e3)


def test_power_beyond_the_reported_limit_is_counted_not_refused(pack):
    s = bat.step(pack, bat.BatteryState(soc=0.5), 40e3, (30e3, 218e3), 1.0)
    assert s.terminal_w == 40e3 and s.over_limit_j == pytest.approx(10e3)
    empty = bat.step(pack, bat.BatteryState(soc=0.0), 10e3, (0.0, 218e3), 1.0)
    assert empty.terminal_w == 0.0 and empty.unserved_j == pytest.approx(10e3)


def test_bms_draws_motor_power_and_accessory_and_reports_every_signal(pack):
    ecu = bat.BmsEcu(pack, accessory_w=600.0)
    assert ecu.state.soc == 0.95 and ecu.period_s == 0.01
    out = ecu.step(0.0, {"MCU_Status": {"MotorDcPower": 20.0}})
    assert ecu.state.terminal_w == pytest.approx(20.6e3)
    assert out["BMS_Status"]["PackCurrent"] == pytest.approx(bat.current_a(350.0, bat.r_int_ohm(pack), 20.6e3))
    assert out["BMS_Status"]["SOC"] < 95.0 and out["BMS_Status"]["PackVoltage"] < 350.0
    assert out["BMS_Limits"] == {"DischargePowerLimit": 218.0, "ChargePowerLimit": pytest.approx(218.0)}
    snap = ecu.snapshot()
    assert snap["accessory_j"] == pytest.approx(6.0) and snap["internal_j"] > snap["terminal_j"]


def test_bms_stops_discharge_at_the_bottom_of_the_window(pack):
    ecu = bat.BmsEcu(dataclasses.replace(pack, initial_soc=0.1001), accessory_w=600.0)
    for k in range(200):
        out = ecu.step(0.01 * k, {"MCU_Status": {"MotorDcPower": 100.0}})
    assert ecu.state.soc <= 0.10 and out["BMS_Limits"]["DischargePowerLimit"] == 0.0


@pytest.mark.parametrize("field,value,fragment", [
    ("battery_class", "lead", "battery_class: expected one of energy, power"),
    ("soc_min", 0.96, "soc_min: expected a value <= 0.95"),
    ("ess_mass_kg", 500.0, "ess_mass_kg: expected a value >= 540"),
    ("initial_soc", 1.5, "initial_soc: expected a value <= 1"),
    ("energy_kwh", 0.0, "energy_kwh: expected a value > 0"),
])
def test_bad_parameters_name_the_field(pack, field, value, fragment):
    with pytest.raises(ValueError, match=fragment):
        dataclasses.replace(pack, **{field: value})
