"""The through-the-road hybrid's choices per interval, and the least charge-sustaining fuel."""

import numpy as np
import pytest

from ecus.fuel_bound import cs_fuel_bound, has_bound
from ecus.fuel_bound.parallel import interval_options
from ecus.hvsc.parallel_modes import launch_speed_rad_per_s
from ecus.plant import battery as bat
from ecus.plant import motor as mot
from hil.cycles import load_cycle
from hil.vehicles import load_vehicle

DT = 1.0


@pytest.fixture(scope="module")
def hev():
    return load_vehicle("pttr-hev").params


def options(p, speed, force):
    launch = launch_speed_rad_per_s(p.engine, 1000.0 * p.parallel.engine_min_power_kw)
    return interval_options(p, "udds", speed, force, DT, launch, 30)


def battery_dsoc(p, dc_w):
    b = p.battery
    i = float(bat.current_a(b.voc_v, bat.r_int_ohm(b), dc_w + p.accessory_w))
    return -b.voc_v * i * DT / (bat.energy_wh(b) * 3600.0)


def test_electric_drive_is_priced_by_the_machine_reducer_and_battery(hev):
    o, met = options(hev, 10.0, 400.0)
    assert met
    off = np.flatnonzero(o.fuel_j == 0.0)
    assert len(off) == 1
    r, red = hev.glider.wheel_radius_m, hev.reducer
    machine = 400.0 * r / red.ratio + red.loss_torque_fraction * hev.motor.torque_max_nm
    dc = float(mot.dc_power_w(hev.motor, machine, 10.0 / r * red.ratio))
    assert o.dsoc[off[0]] == pytest.approx(battery_dsoc(hev, dc))


def test_the_engine_never_runs_below_its_floor(hev):
    for speed, force in ((3.0, 300.0), (10.0, 200.0), (25.0, 900.0), (15.0, -500.0)):
        o, _ = options(hev, speed, force)
        on = o.fuel_j > 0.0
        assert on.any()
        assert np.all(o.shaft_j[on] / DT >= 1000.0 * hev.parallel.engine_min_power_kw * (1 - 1e-9))


def test_braking_regenerates_or_leaves_it_to_friction(hev):
    o, _ = options(hev, 15.0, -1500.0)
    off = o.dsoc[o.fuel_j == 0.0]
    assert off.max() > 0.0                                  # regen charges the battery
    assert off.min() == pytest.approx(battery_dsoc(hev, 0.0))  # friction alone: the accessory load only
    slow, _ = options(hev, 0.5, -1500.0)                     # below the regen cut-off: friction only
    assert np.allclose(slow.dsoc[slow.fuel_j == 0.0], battery_dsoc(hev, 0.0))


def test_a_demand_beyond_the_powertrain_is_reported(hev):
    _, met = options(hev, 20.0, 20000.0)
    assert not met


def test_the_udds_bound_converges_and_is_charge_sustaining(hev):
    udds = load_cycle("udds")
    fine, coarse = cs_fuel_bound(hev, udds), cs_fuel_bound(hev, udds, soc_step=0.001)
    assert fine["fuel_wh_per_km"] == pytest.approx(coarse["fuel_wh_per_km"], rel=0.01)
    assert fine["intervals_short"] == 0
    assert fine["soc_end"] >= fine["soc_start"]
    assert fine["net_battery_wh_per_km"] > -0.01 * fine["fuel_wh_per_km"]  # |net| < 1 % of fuel (§9)
    assert 30.0 < fine["avg_engine_eff_pct"] <= 100.0 * hev.engine.peak_eff + 1e-9


@pytest.mark.parametrize("name", ["parallel-bas", "bev", "conv-100kw"])
def test_cars_without_a_bound_are_refused(name):
    assert not has_bound(load_vehicle(name).params)
    with pytest.raises(ValueError, match="series and through-the-road"):
        cs_fuel_bound(load_vehicle(name).params, load_cycle("udds"))
