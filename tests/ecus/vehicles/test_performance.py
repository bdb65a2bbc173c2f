"""The shared performance helpers: the engine's WOT wheel force over the gears, a machine's wheel
force through a reducer, the grade-hold power and the performance section itself."""

from types import SimpleNamespace

import numpy as np
import pytest

from ecus.plant.driveline import output_torque_nm
from ecus.plant.engine import wot_torque_nm
from ecus.plant.gearbox import overall_ratio
from ecus.plant.glider import resistance_force_n
from ecus.vehicles import catalog
from ecus.vehicles.performance import (ACCEL_DURATION_S, ACCEL_TARGET_M_PER_S, engine_wot_wheel_force_n,
                                       hold_power_w, machine_wheel_force_n, performance)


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


# --- a machine through a single-speed reducer -----------------------------------------------------

@pytest.fixture(scope="module")
def bev():
    return catalog.params("bev")


def test_the_shaft_power_cap_sets_the_torque_above_base_speed(bev):
    m, red, r = bev.motor, bev.reducer, bev.glider.wheel_radius_m
    v, cap_w = 20.0, 5000.0  # a cap far below the envelope and the DC budget
    omega = v / r * red.ratio
    by_hand = (cap_w / omega - red.loss_torque_fraction * m.torque_max_nm) * red.ratio / r
    assert machine_wheel_force_n(m, red, r, v, 1e6, cap_w) == pytest.approx(by_hand, rel=1e-12)


def test_no_shaft_power_cap_at_standstill(bev):
    m, red, r = bev.motor, bev.reducer, bev.glider.wheel_radius_m
    full = machine_wheel_force_n(m, red, r, 0.0, 1e6)
    assert full > 0.0
    assert machine_wheel_force_n(m, red, r, 0.0, 1e6, 1.0) == full


def test_the_dc_budget_limits_the_force_and_none_gives_none(bev):
    m, red, r = bev.motor, bev.reducer, bev.glider.wheel_radius_m
    v = 25.0
    assert 0.0 < machine_wheel_force_n(m, red, r, v, 20e3) < machine_wheel_force_n(m, red, r, v, 100e3)
    assert machine_wheel_force_n(m, red, r, v, 0.0) == 0.0


def test_the_reducer_drag_comes_off(bev):
    m, red, r = bev.motor, bev.reducer, bev.glider.wheel_radius_m
    no_drag = SimpleNamespace(ratio=red.ratio, drag_nm=lambda _t: 0.0)
    drag_at_wheel_n = red.loss_torque_fraction * m.torque_max_nm * red.ratio / r
    assert drag_at_wheel_n > 0.0
    assert machine_wheel_force_n(m, no_drag, r, 10.0, 1e6) - machine_wheel_force_n(m, red, r, 10.0, 1e6) \
        == pytest.approx(drag_at_wheel_n, rel=1e-12)


def test_hold_power_spreads_the_energy_over_20_minutes():
    assert hold_power_w(1000.0) == pytest.approx(3000.0, rel=1e-15)  # 1 kWh over 1/3 h


# --- the performance section ----------------------------------------------------------------------

class FakeBench:
    """Records the launch cycle; its run is a 3 m/s² ramp (VDS snapshot k = the speed at t_k + dt)."""

    def __init__(self):
        self.cycles, self.runs = [], []

    def make_cycle(self, name, time_s, speed_m_per_s):
        self.cycles.append((name, list(time_s), list(speed_m_per_s)))
        return name

    def run(self, cycle):
        self.runs.append(cycle)
        t = np.arange(0.0, 20.0, 1.0)
        return SimpleNamespace(history={"t_s": t, "VDS.speed_m_per_s": 3.0 * t})


def grade_force(g, grade):
    """A drive that exactly holds ``grade`` at GVWR at every speed."""
    return lambda v: float(resistance_force_n(g, v, grade, g.gvwr_kg))


def test_performance_runs_a_full_pedal_launch_and_reads_0_60(car):
    bench = FakeBench()
    out = performance(bench, car.glider, grade_force(car.glider, 0.05))
    assert bench.cycles == [("acceleration", [0.0, ACCEL_DURATION_S], [ACCEL_TARGET_M_PER_S] * 2)]
    assert ACCEL_TARGET_M_PER_S > 27.0 and bench.runs == ["acceleration"]
    # 3 m/s per s, shifted by one 1 s sample: 60 mph (26.8224 m/s) at 26.8224 / 3 + 1 s
    assert out["zero_to_60_s"] == pytest.approx(26.8224 / 3.0 + 1.0, rel=1e-12)


def test_performance_gradeability_on_the_continuous_force_else_the_available(car):
    g = car.glider
    both = performance(FakeBench(), g, grade_force(g, 0.10), grade_force(g, 0.04))
    assert both["gradeability_pct"] == pytest.approx(4.0, abs=1e-9)
    alone = performance(FakeBench(), g, grade_force(g, 0.10))
    assert alone["gradeability_pct"] == pytest.approx(10.0, abs=1e-9)


def test_performance_top_speed_in_kph_where_the_force_runs_out(car):
    g = car.glider
    to_40 = lambda v: float(resistance_force_n(g, v)) + 1.0 if v < 40.0 else 0.0  # noqa: E731
    out = performance(FakeBench(), g, to_40, grade_force(g, 0.0))
    assert 3.6 * 39.9 < out["top_speed_kph"] < 3.6 * 40.0


def test_performance_duration_and_run_are_the_vehicles(car):
    bench, seen = FakeBench(), []
    def run(launch):
        seen.append(launch)
        return bench.run(launch)
    performance(bench, car.glider, grade_force(car.glider, 0.05), duration_s=40.0, run=run)
    assert bench.cycles[0][1] == [0.0, 40.0] and seen == ["acceleration"]
