"""The battery-electric car on the bench: the study's table, energy balance, BMS limits through frames,
an empty battery, the plot, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ecus.plant.motor import propel_torque_for_dc_nm
from hil.runtime.runner import Bench
from hil.study.tables import vehicle_table
from hil.study.validation import compare, load_targets
from hil.vehicles import load_vehicle

CYCLES = ("udds", "hwfet", "us06")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def bev():
    """`hil table bev` and its three forward runs, computed once on the direct path (tests/hil/runtime/
    test_direct.py holds it to the bus path; `hil validate` runs the table over CAN)."""
    done = vehicle_table(load_vehicle("bev"), bus=False)
    return done.table, {c: done.bench.run(c) for c in CYCLES}  # the table's runs, kept by the bench


def write_cycle(path: Path, knots_t, knots_v) -> Path:
    t = np.arange(0.0, knots_t[-1] + 1.0)
    v = np.interp(t, knots_t, knots_v)
    path.write_text("time_s,speed_mps\n" + "".join(f"{a:g},{b:g}\n" for a, b in zip(t, v)))
    return path


@pytest.fixture
def brisk_launch(tmp_path: Path) -> Path:
    """A brisk launch: 0 → 20 m/s in 12 s (1.67 m/s², about 75 kW at the wheels at the end), hold, stop."""
    return write_cycle(tmp_path / "launch.csv", [0, 2, 14, 25, 35, 40], [0, 0, 20, 20, 0, 0])


@pytest.fixture
def cruise_cycle(tmp_path: Path) -> Path:
    """Up to 15 m/s and hold for a minute: about 1 km."""
    return write_cycle(tmp_path / "cruise.csv", [0, 2, 10, 75, 80], [0, 0, 15, 15, 0])


@pytest.mark.slow
def test_table_is_within_the_studys_tolerance(bev):
    table, runs = bev
    rows = compare(load_targets()["bev"], table)
    assert len(rows) == 23
    assert all(r.ok for r in rows), [(r.section, r.metric, r.study, r.ours) for r in rows if not r.ok]
    assert {c: r.trace_misses for c, r in runs.items()} == {c: 0 for c in CYCLES}
    assert table["performance"]["top_speed_kph"] >= 135
    assert set(table) == {"udds", "hwfet", "combined", "us06", "performance"}


@pytest.mark.slow
@pytest.mark.parametrize("cycle", CYCLES)
def test_energy_balances(bev, cycle):
    """Battery internal energy = Σ losses + net tractive energy, within 0.5 % (we get < 0.01 %)."""
    m = bev[1][cycle].metrics
    internal_kj = m["battery_dc_wh_per_km"] * m["distance_km"] * 3.6
    net_kj = m["net_tractive_wh_per_km"] * m["distance_km"] * 3.6
    assert set(m["losses_kj"]) == {"motor", "battery", "driveline", "friction_brake", "accessory"}
    assert all(v > 0 for v in m["losses_kj"].values())
    assert abs(internal_kj - sum(m["losses_kj"].values()) - net_kj) < 0.005 * internal_kj
    assert abs(m["energy_balance_error_pct"]) < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("cycle", CYCLES)
def test_metrics_follow_their_definitions(bev, cycle):
    m = bev[1][cycle].metrics
    dc = m["battery_dc_wh_per_km"]
    assert m["net_battery_wh_per_km"] == dc > m["battery_terminal_wh_per_km"]  # discharged; I²R on top
    assert m["grid_ac_wh_per_km"] == pytest.approx(dc / 0.87)
    assert m["wtw_ghg_g_per_km"] == pytest.approx(m["grid_ac_wh_per_km"] * 0.648)
    assert m["range_km"] == pytest.approx(65.5e3 * 0.85 / dc)
    assert m["road_load_powertrain_eff_pct"] == pytest.approx(100 * m["net_tractive_wh_per_km"] / dc)
    assert 0 < m["regen_recovered_wh_per_km"] < -m["braking_wh_per_km"]
    accessory_kj = 0.6 * bev[1][cycle].history["t_s"][-1]
    assert m["losses_kj"]["accessory"] == pytest.approx(accessory_kj, rel=0.001)
    assert m["bms_over_limit_wh"] < 0.01 and m["soc_end"] < m["soc_start"] == pytest.approx(0.95)


@pytest.mark.slow
def test_regen_recovers_and_the_friction_brake_takes_about_the_rest(bev):
    m = bev[1]["udds"].metrics
    braking_kj = -m["braking_wh_per_km"] * m["distance_km"] * 3.6
    assert 0.1 * braking_kj < m["losses_kj"]["friction_brake"] < 0.25 * braking_kj  # 15 % + low-speed cut-off


def test_bms_discharge_limit_limits_motor_torque(brisk_launch):
    full = Bench(load_vehicle("bev")).run(str(brisk_launch))
    limited = Bench(load_vehicle("bev", {"battery.discharge_limit_kw": 30.0})).run(str(brisk_launch))
    assert full.trace_misses == 0 and limited.trace_misses > 0
    h, hf = limited.history, full.history
    assert h["BMS.discharge_limit_w"].max() == 30e3
    fast, fast_full = h["MCU.speed_rad_per_s"] > 350.0, hf["MCU.speed_rad_per_s"] > 350.0
    assert h["MCU.torque_nm"][fast].max() < 0.6 * hf["MCU.torque_nm"][fast_full].max()
    motor = load_vehicle("bev").params.motor
    i = np.nonzero(fast)[0][0]
    allowed = propel_torque_for_dc_nm(motor, h["MCU.speed_rad_per_s"][i], 30e3 - 600.0)
    assert h["HVSC.torque_max_propel_nm"][i] == pytest.approx(allowed, rel=0.01)
    assert (h["MCU.dc_w"] + 600.0).max() < 30e3 * 1.02  # motor + DC/DC within the limit the BMS reports
    m = limited.metrics  # the HVSC's frame latency overshoots a little while speed rises; counted, < 1 %
    assert 0 < m["bms_over_limit_wh"] < 0.01 * m["battery_terminal_wh_per_km"] * m["distance_km"]


def test_set_discharge_limit_on_the_command_line(hil, brisk_launch):
    r = hil("run", "bev", "--cycle", brisk_launch, "--set", "battery.discharge_limit_kw=30", "--json")
    assert r.code == 0, r.err
    assert r.json()["trace_misses"] > 0


def test_empty_battery_stops_propelling_and_reports_trace_misses(hil, cruise_cycle):
    r = hil("run", "bev", "--cycle", cruise_cycle, "--set", "battery.initial_soc=0.1003", "--json")
    assert r.code == 0 and "Traceback" not in r.err, r.err
    result = r.json()
    assert result["trace_misses"] > 0 and result["metrics"]["soc_lowest"] <= 0.10
    run = Bench(load_vehicle("bev", {"battery.initial_soc": 0.1003})).run(str(cruise_cycle))
    h = run.history
    empty = np.nonzero(h["BMS.discharge_limit_w"] == 0.0)[0]
    assert len(empty) and h["t_s"][empty[0]] < 40.0
    after = h["t_s"] > h["t_s"][empty[0]] + 0.5
    assert h["HVSC.torque_max_propel_nm"][after].max() == 0.0 and h["MCU.torque_nm"][after].max() <= 0.0
    assert h["VDS.speed_m_per_s"][after][-1] < h["VDS.speed_m_per_s"][empty[0]]  # coasting down


def test_plot_writes_a_readable_png(hil, cruise_cycle, tmp_path):
    pytest.importorskip("matplotlib")
    from matplotlib.image import imread

    out = tmp_path / "bev.png"
    r = hil("plot", "bev", "--cycle", cruise_cycle, "--out", out)
    assert r.code == 0, r.err
    data = out.read_bytes()
    assert data[:8] == PNG_SIGNATURE and len(data) > 50_000
    assert imread(out).shape[0] > 1000


@pytest.mark.parametrize("setting,fragment", [
    ("battery.soc_min=0.99", "battery.soc_min: expected a value <= 0.95, got 0.99"),
    ("battery.battery_class=lead", "battery.battery_class: expected one of energy, power"),
    ("motor.power_max_kw=400", "motor.power_max_kw: base speed"),
    ("hvsc.regen_fraction=2", "hvsc.regen_fraction: expected a value <= 1, got 2"),
    ("battery.discharge_limit_kw=-5", "battery.discharge_limit_kw: expected a value >= 0, got -5"),
])
def test_bad_values_name_the_file_and_key(hil, setting, fragment):
    r = hil("run", "bev", "--cycle", "udds", "--set", setting)
    assert r.code == 2 and r.err.startswith("hil: error: ") and "Traceback" not in r.err
    assert "bev.yaml" in r.err and fragment in r.err, r.err
