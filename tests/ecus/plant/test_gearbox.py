"""Shift schedules, redline protection, launch device, kick-down, parameter checks."""

import dataclasses
import math

import pytest

from ecus.plant import gearbox as gb
from ecus.plant.driveline import output_torque_nm
from ecus.vehicles import catalog

MPH = 0.44704
RPM = 2 * math.pi / 60


@pytest.fixture(scope="module")
def box():
    return catalog.params("conv-100kw").gearbox


@pytest.mark.parametrize("mph,gear", [(0, 1), (9.9, 1), (10, 2), (25, 3), (49.9, 5), (50, 6), (80, 6)])
def test_udds_windows(box, mph, gear):
    assert gb.select_gear(box, "udds", mph * MPH, 0.32, 1e9) == gear


def test_upshift_early_at_redline(box):
    v = 14.9 * MPH  # US06 keeps first gear below 15 mph
    assert gb.select_gear(box, "us06", v, 0.32, 1e9) == 1
    first_rpm = v / 0.32 * gb.overall_ratio(box, 1) / RPM
    assert gb.select_gear(box, "us06", v, 0.32, (first_rpm - 1) * RPM) == 2


def test_launch_device_conserves_power_up_to_its_stall_ratio(box):
    assert gb.launch_multiplication(box, 80.0, 100.0) == 1.0
    assert gb.launch_multiplication(box, 80.0, 60.0) == pytest.approx(80 / 60)
    assert gb.launch_multiplication(box, 80.0, 1.0) == box.launch_torque_ratio


def test_user_cycles_use_the_udds_schedule():
    assert gb.schedule_for("my.csv") == "udds" and gb.schedule_for("us06") == "us06"


def test_kickdown_uses_the_acceleration_schedule(box):
    ecu = gb.GearboxEcu(box, 0.32, 800 * RPM, 6500 * RPM, "udds")
    rx = {"ECM_Status": {"EngineSpeed": 3000.0, "EngineTorque": 100.0}, "VDS_Status": {"VehicleSpeed": 20 * 1.609344},
          "DRIVER_Pedals": {"AccelPedalPos": 50.0}}
    assert ecu.step(0.0, rx)["TCM_Status"]["GearActual"] == 3
    rx["DRIVER_Pedals"]["AccelPedalPos"] = 100.0
    assert ecu.step(0.01, rx)["TCM_Status"]["GearActual"] == 1


def test_wrong_length_ratio_list(box):
    with pytest.raises(ValueError, match=r"shift_mph.udds: expected 4 upshift speeds for 5 gears, got 5"):
        dataclasses.replace(box, ratios=box.ratios[:5])


def test_decreasing_schedule_rejected():
    with pytest.raises(ValueError, match="increasing"):
        gb.ShiftSchedules((10, 5), (1, 2), (1, 2), (1, 2))


def test_wheel_torque_through_the_slipping_launch_device_and_the_driveline():
    g = catalog.params("conv-100kw").gearbox
    locked = gb.wheel_torque_nm(g, 3, 100.0, 250.0, 250.0)
    assert locked == pytest.approx(output_torque_nm(g.driveline, 100.0, 250.0, gb.overall_ratio(g, 3)))
    slipping = gb.wheel_torque_nm(g, 1, 100.0, 120.0, 40.0)   # 3:1 slip, the stall ratio (2) caps it
    assert slipping == pytest.approx(output_torque_nm(g.driveline, 200.0, 60.0, gb.overall_ratio(g, 1)))


def test_the_tyres_cap_the_wheel_torque_and_the_slip_is_driveline_loss(box):
    free = gb.GearboxEcu(box, 0.32, 800 * RPM, 6500 * RPM, "udds")
    capped = gb.GearboxEcu(box, 0.32, 800 * RPM, 6500 * RPM, "udds", wheel_torque_max_nm=1000.0)
    rx = {"ECM_Status": {"EngineSpeed": 2000.0, "EngineTorque": 150.0}, "VDS_Status": {"VehicleSpeed": 15.0},
          "DRIVER_Pedals": {"AccelPedalPos": 50.0}}
    t_free = free.step(0.0, rx)["TCM_Status"]["OutputTorque"]
    assert t_free > 1000.0 and capped.step(0.0, rx)["TCM_Status"]["OutputTorque"] == 1000.0
    assert capped.state.input_j == free.state.input_j and capped.state.output_j < free.state.output_j
