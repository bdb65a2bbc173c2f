"""The through-the-road hybrid's choices per interval, and the least charge-sustaining fuel."""

import dataclasses

import numpy as np
import pytest

from ecus.fuel_bound import SOC_STEP_WH, cs_fuel_bound, has_bound, soc_step_for
from ecus.fuel_bound.parallel import interval_options
from ecus.hvsc.parallel_modes import launch_speed_rad_per_s, min_bsfc_line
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


@pytest.fixture(scope="module")
def phev():
    return load_vehicle("pttr-phev").params


def test_the_soc_grid_step_is_energy_so_a_large_pack_ends_where_asked(phev):
    """The grid's step is ``SOC_STEP_WH`` of the pack, not a fixed fraction of SOC: with 0.0005 of the
    7.1 kWh pack (3.6 Wh) the policy's replay ended 0.0015 of SOC (11 Wh) above its start on the UDDS
    and the bound came out 0.4 % high. Here it ends within 1 Wh per km of its target."""
    b = cs_fuel_bound(phev, load_cycle("udds"))
    assert soc_step_for(phev) * bat.energy_wh(phev.battery) == pytest.approx(SOC_STEP_WH)
    assert b["soc_end"] >= b["soc_start"]
    assert -0.5 < b["net_battery_wh_per_km"] <= 0.0


def test_the_bound_at_a_runs_soc_change_is_below_the_balanced_bound(phev):
    """A CS run is balanced within 1 % of its fuel energy; its bound is taken at its own SOC change
    (``soc_change``): a run that ends 0.005 lower may burn about 3 Wh of fuel per Wh drawn less."""
    udds = load_cycle("udds")
    balanced, drawn = cs_fuel_bound(phev, udds), cs_fuel_bound(phev, udds, soc_change=-0.005)
    assert drawn["soc_end"] >= drawn["soc_start"] - 0.005
    saved = balanced["fuel_wh_per_km"] - drawn["fuel_wh_per_km"]
    assert 2.0 * drawn["net_battery_wh_per_km"] < saved < 4.0 * drawn["net_battery_wh_per_km"]


def test_the_line_only_and_any_gear_bounds_narrow_and_widen_the_choices(phev):
    """``line_only``: the engine off or on its minimum-BSFC line (within floor and WOT), the least fuel
    of any "line or off" strategy (the plug-in's CS, 9.3.1); ``any_gear``: every gear under redline.
    On a UDDS stretch the first burns more than the bound, the second no more."""
    line = min_bsfc_line(phev.engine)
    launch = launch_speed_rad_per_s(phev.engine, 1000.0 * phev.parallel.engine_min_power_kw)
    o, met = interval_options(phev, "udds", 12.0, 600.0, DT, launch, 30, line)
    assert met and len(o.fuel_j) <= 1 + 2                        # off, and the line in at most two gears
    full, _ = interval_options(phev, "udds", 12.0, 600.0, DT, launch, 30, None, True)
    sched, _ = interval_options(phev, "udds", 12.0, 600.0, DT, launch, 30)
    assert len(full.fuel_j) > len(sched.fuel_j)
    udds = load_cycle("udds")
    keep = udds.time_s <= 333.0
    seg = dataclasses.replace(udds, time_s=udds.time_s[keep], speed_m_per_s=udds.speed_m_per_s[keep],
                              grade=udds.grade[keep])
    bound = cs_fuel_bound(phev, seg)["fuel_wh_per_km"]
    assert cs_fuel_bound(phev, seg, line_only=True)["fuel_wh_per_km"] > bound
    assert cs_fuel_bound(phev, seg, any_gear=True)["fuel_wh_per_km"] <= bound + 1e-9


def test_the_engine_alone_meeting_the_demand_is_a_choice(hev):
    """Where the engine alone can meet a propelling demand (the five modes' mode 3, ECMS) the machine is
    disabled: no standby loss, no reducer drag, the battery carries the accessory load only. On a grid
    of torques alone the machine made up a small rest (pttr-phev UDDS bound 1.9 Wh/km high): in first
    gear at 4 m/s the grid's wheel torques lie 58 N·m apart, wider than the reducer's drag."""
    o, met = options(hev, 4.0, 2850.0)
    burning = o.fuel_j > 0.0
    assert met and np.isclose(o.dsoc[burning], battery_dsoc(hev, 0.0), rtol=1e-9, atol=0.0).any()
