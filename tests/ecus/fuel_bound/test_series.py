"""The series hybrid's choices per interval: the genset off or on its operating line above its minimum,
the machine through the reducer, the battery taking the difference within its peak power."""

import numpy as np
import pytest

from ecus.fuel_bound import machine as fbm
from ecus.fuel_bound.series import genset_points, interval_options
from ecus.plant import battery as bat
from hil.vehicles import load_vehicle

DT = 1.0


@pytest.fixture(scope="module")
def car():
    return load_vehicle("series-base").params


def test_the_genset_is_off_or_on_its_line_above_its_minimum(car):
    points = genset_points(car)
    assert points[0] == (0.0, 0.0, 0.0)
    electric, fuel, shaft = (np.array(x) for x in zip(*points[1:]))
    assert electric.min() >= 1000.0 * car.hvsc.genset.min_power_kw
    assert np.all(electric < shaft) and np.all(shaft < fuel)      # generator and engine losses
    assert electric.max() <= 1000.0 * car.generator.continuous_power_kw


def test_each_genset_power_that_fits_the_battery_is_a_choice(car):
    o, met = interval_options(car, 15.0, 600.0, DT, genset_points(car))
    assert met
    mc = fbm.at_speed(car, 15.0)
    load = fbm.dc_power_w(car, mc, fbm.torque_for_wheel_nm(mc, 600.0 * car.glider.wheel_radius_m)) + car.accessory_w
    discharge, charge = bat.power_limits_w(car.battery, 0.6)
    fits = [(f * DT, fbm.dsoc(car, load - e, DT)) for e, f, _ in genset_points(car) if -charge <= load - e <= discharge]
    assert len(o.fuel_j) == len(fits)
    assert np.allclose(o.fuel_j, [f for f, _ in fits]) and np.allclose(o.dsoc, [d for _, d in fits])


def test_braking_regenerates_or_leaves_it_to_friction(car):
    o, _ = interval_options(car, 15.0, -1500.0, DT, genset_points(car))
    off = o.dsoc[o.fuel_j == 0.0]
    assert len(off) == 2 and off.max() > 0.0 and off.min() == pytest.approx(fbm.dsoc(car, car.accessory_w, DT))


def test_a_demand_beyond_the_machine_is_reported(car):
    _, met = interval_options(car, 20.0, 20000.0, DT, genset_points(car))
    assert not met
