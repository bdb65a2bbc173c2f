"""The engine's WOT wheel force over the gears (top speed and gradeability use it)."""

import pytest

from ecus.plant.driveline import output_torque_nm
from ecus.plant.engine import wot_torque_nm
from ecus.plant.gearbox import overall_ratio
from ecus.vehicles import catalog
from ecus.vehicles.performance import engine_wot_wheel_force_n


@pytest.fixture(scope="module")
def car():
    return catalog.params("conv-100kw")


def test_at_rest_first_gear_at_idle_gives_the_most_force(car):
    e, box, r = car.engine, car.gearbox, car.glider.wheel_radius_m
    ratio = overall_ratio(box, 1)
    first = output_torque_nm(box.driveline, wot_torque_nm(e, e.idle_rad_per_s), e.idle_rad_per_s, ratio)
    assert engine_wot_wheel_force_n(e, box, r, 0.0, 0.0) == first / r


def test_the_accessory_load_comes_off_the_wot_torque(car):
    e, box, r = car.engine, car.gearbox, car.glider.wheel_radius_m
    v = 20.0
    assert engine_wot_wheel_force_n(e, box, r, v, car.accessory_w) < engine_wot_wheel_force_n(e, box, r, v, 0.0)


def test_no_force_where_every_gear_passes_redline(car):
    e, box, r = car.engine, car.gearbox, car.glider.wheel_radius_m
    v_top_gear_redline = e.redline_rad_per_s / overall_ratio(box, len(box.ratios)) * r
    assert engine_wot_wheel_force_n(e, box, r, 0.99 * v_top_gear_redline, 0.0) > 0.0
    assert engine_wot_wheel_force_n(e, box, r, 1.01 * v_top_gear_redline, 0.0) == 0.0
