"""Conventional and diesel cars on the bench: reference values, trends, energy balance, bad input."""

import pytest

from hil.study.tables import vehicle_table
from hil.study.validation import compare, load_targets
from hil.vehicles import load_vehicle

CONVENTIONAL = ("conv-100kw-pl", "conv-100kw", "conv-84kw", "conv-116kw", "conv-100kw-noacc",
                "diesel-95kw", "diesel-78kw", "diesel-113kw")
CYCLES = ("udds", "hwfet", "us06")


#: the one car whose table runs over CAN here (about 20 s); the others take the direct path, which
#: tests/hil/runtime/test_direct.py holds to the bus path for every vehicle (and `hil validate` runs
#: them all over CAN)
OVER_CAN = "conv-100kw"


@pytest.fixture(scope="session")
def tables():
    """Each vehicle's `hil table` and forward runs, computed once."""
    cache = {}

    def table(name):
        if name not in cache:
            done = vehicle_table(load_vehicle(name), bus=name == OVER_CAN)
            cache[name] = (done.table, {c: done.bench.run(c) for c in CYCLES})
        return cache[name]
    return table


@pytest.mark.slow
@pytest.mark.parametrize("name", ("conv-100kw-pl", "conv-100kw", "diesel-95kw"))
def test_reference_cars_follow_every_cycle(tables, name):
    assert tables(name)[1]["udds"].mode == ("lockstep" if name == OVER_CAN else "direct")
    assert {c: r.trace_misses for c, r in tables(name)[1].items()} == {c: 0 for c in CYCLES}


@pytest.mark.slow
@pytest.mark.parametrize("name", CONVENTIONAL)
def test_energy_balances(tables, name):
    table, runs = tables(name)
    for cycle, run in runs.items():
        m = run.metrics
        fuel_kj = m["fuel_wh_per_km"] * m["distance_km"] * 3.6
        net_kj = m["net_tractive_wh_per_km"] * m["distance_km"] * 3.6
        assert set(m["losses_kj"]) == {"engine", "driveline", "accessory", "friction_brake"}
        assert abs(fuel_kj - sum(m["losses_kj"].values()) - net_kj) < 0.005 * fuel_kj, cycle
        assert all(v >= 0 for v in m["losses_kj"].values())
    assert set(table) == {"udds", "hwfet", "combined", "us06", "performance"}


@pytest.mark.slow
def test_power_loss_car_reproduces_the_study_without_calibration(tables):
    table, _ = tables("conv-100kw-pl")
    rows = compare(load_targets()["conv-100kw-pl"], table)
    energy = [r for r in rows if r.section != "performance" and r.metric != "road_load_powertrain_eff_pct"]
    assert all(r.ok for r in energy), [(r.section, r.metric) for r in energy if not r.ok]
    # power-limited and limited by the tyres (docs/models.md §10 rev.): the study's 7.6 s
    assert table["performance"]["zero_to_60_s"] == pytest.approx(7.6, abs=0.5)
    for cycle in ("hwfet", "us06"):  # our figure is net tractive over fuel, by definition (docs/models.md §9)
        m = table[cycle]
        assert m["road_load_powertrain_eff_pct"] == pytest.approx(100 * m["net_tractive_wh_per_km"] / m["fuel_wh_per_km"])


def test_every_road_load_efficiency_reference_is_its_own_tables_net_over_energy():
    """The revised references leave out the rows that contradict their own table (docs/validation_notes.md):
    each row kept is net tractive over fuel (or battery DC) energy of that row, within rounding."""
    checked = 0
    for name, ref in load_targets().items():
        for section in (ref, ref.get("cs", {})):
            for cycle, row in section.items():
                if not isinstance(row, dict) or "road_load_powertrain_eff_pct" not in row:
                    continue
                energy = row.get("fuel_wh_per_km") or row.get("battery_dc_wh_per_km")
                own = 100 * row["net_tractive_wh_per_km"] / energy
                assert abs(own - row["road_load_powertrain_eff_pct"]) < 0.03 * own, (name, cycle)
                checked += 1
    assert checked >= 10


@pytest.mark.slow
def test_calibration_brings_conv_100kw_fuel_to_the_study_on_udds_and_hwfet(tables):
    table, _ = tables("conv-100kw")
    target = load_targets()["conv-100kw"]
    for cycle in ("udds", "hwfet", "combined"):
        assert table[cycle]["fuel_wh_per_km"] == pytest.approx(target[cycle]["fuel_wh_per_km"], rel=0.05)


@pytest.mark.slow
def test_engine_size_trend(tables):
    fuel = {n: tables(n)[0]["combined"]["fuel_wh_per_km"] for n in ("conv-84kw", "conv-100kw", "conv-116kw")}
    accel = {n: tables(n)[0]["performance"]["zero_to_60_s"] for n in fuel}
    assert fuel["conv-84kw"] < fuel["conv-100kw"] < fuel["conv-116kw"]
    assert accel["conv-84kw"] > accel["conv-100kw"] > accel["conv-116kw"]
    diesel = {n: tables(n)[0]["combined"]["fuel_wh_per_km"] for n in ("diesel-78kw", "diesel-95kw", "diesel-113kw")}
    assert diesel["diesel-78kw"] < diesel["diesel-95kw"] < diesel["diesel-113kw"]


@pytest.mark.slow
def test_no_accessory_burns_less(tables):
    for cycle in CYCLES:
        assert tables("conv-100kw-noacc")[0][cycle]["fuel_wh_per_km"] < tables("conv-100kw")[0][cycle]["fuel_wh_per_km"]


@pytest.mark.slow
def test_performance_targets_of_conv_100kw(tables):
    perf = tables("conv-100kw")[0]["performance"]
    assert perf["zero_to_60_s"] == pytest.approx(9.1, abs=0.5)
    assert perf["top_speed_kph"] >= 160 and perf["gradeability_pct"] >= 6


@pytest.mark.parametrize("setting,fragment", [
    ("engine.displacement_l=-1.8", "engine.displacement_l: expected a value > 0, got -1.8"),
    ("engine.fuel=E99", "engine.fuel: expected one of E10, E85, B20, got 'E99'"),
    ("gearbox.ratios=[4.58,2.96,1.91]", "expected 2 upshift speeds for 3 gears, got 5"),
    ("gearbox.ratios=fast", "gearbox.ratios: expected a list, got 'fast'"),
    ("engine.calibration=magic", "engine.calibration: expected one of none, e10_si"),
])
def test_bad_engine_and_gearbox_values(hil, setting, fragment):
    result = hil("run", "conv-100kw", "--cycle", "udds", "--set", setting)
    assert result.code == 2 and result.err.startswith("hil: error: ") and "Traceback" not in result.err
    assert "conv-100kw.yaml" in result.err and fragment in result.err, result.err
