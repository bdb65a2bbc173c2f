"""The series hybrids on the bench: the genset's strategies and minimum times, charge balance, charge
depletion, the utility factor, energy balance, the plots, bad input.

The full tables take minutes (`hil table series-base` about 100 s, `series-phev` several minutes);
docs/validation.md has them. Here the procedures run on short segments of the study's cycles.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ecus.fuel_bound import fuel_bound
from ecus.vehicles import charge
from hil.runtime.runner import Bench
from hil.vehicles import load_vehicle

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
CARS = ("series-base", "series-phev")


def segment(bench: Bench, name: str, end_s: float, label: str | None = None):
    """The first ``end_s`` seconds of a study cycle (each ends at a stop in what we use)."""
    c = bench.cycle(name)
    keep = c.time_s <= end_s
    return bench.make_cycle(label or f"{name}-{end_s:g}", c.time_s[keep], c.speed_m_per_s[keep])


def run_from(car: str, cycle: str, end_s: float, soc: float, overrides: dict | None = None, bus: bool = True,
             label: str | None = None):
    bench = Bench(load_vehicle(car, {**(overrides or {}), "battery.initial_soc": soc}), bus=bus)
    return bench.run(segment(bench, cycle, end_s, label))


def cycle_floor(vehicle, cycle: str) -> float:
    """The CS band's floor on a cycle: thermostatic, the cycle's own band if the file has one."""
    g = vehicle.params.hvsc.genset
    return (g.for_cycle(cycle) if vehicle.params.hvsc.strategy == "thermostatic" else g).soc_on


@pytest.fixture(scope="module")
def runs():
    """Short runs, each once: both strategies on a US06 and a UDDS stretch from the CS band's floor,
    each stretch named after its cycle so that the cycle's own parameters apply (series-base's US06
    band and shortfall rule); series-base's thermostatic runs over CAN, the others on the direct path
    (which tests/hil/runtime/test_direct.py holds to the bus path)."""
    out = {}
    for car in CARS:
        for strategy in ("thermostatic", "load_following"):
            vehicle = load_vehicle(car, {"hvsc.strategy": strategy})
            for cycle, end_s in (("us06", 128.0), ("udds", 333.0)):
                over_can = (car, strategy) == ("series-base", "thermostatic")
                out[car, strategy, cycle] = run_from(car, cycle, end_s, cycle_floor(vehicle, cycle) + 0.02,
                                                     {"hvsc.strategy": strategy}, bus=over_can, label=cycle)
    return out


def small_pack(kwh: float) -> dict:
    """series-phev overrides for a smaller pack of the same internal resistance (so the same power)."""
    return {"battery.energy_kwh": kwh, "battery.r_int_ohm_kwh": 1.2 * kwh / 7.1}


def switch_times(history) -> np.ndarray:
    on = history["HVSC.genset_on"]
    return history["t_s"][1:][np.diff(on) != 0.0]


def test_utility_factor_matches_j2841_fleet_values():
    mile = 1.609344
    assert charge.utility_factor(10 * mile) == pytest.approx(0.228, abs=0.01)
    assert charge.utility_factor(40 * mile) == pytest.approx(0.617, abs=0.01)
    assert charge.utility_factor(33.8) == pytest.approx(0.41, abs=0.005)  # the study's series-phev
    assert charge.utility_factor(0.0) == 0.0


@pytest.mark.slow
def test_runs_follow_the_trace_and_balance_energy(runs):
    assert {k for k, r in runs.items() if r.mode == "lockstep"} == {("series-base", "thermostatic", c)
                                                                     for c in ("us06", "udds")}
    for key, r in runs.items():
        m = r.metrics
        assert r.trace_misses == 0, (key, m["max_speed_error_mph"])
        assert abs(m["energy_balance_error_pct"]) < 0.5, key
        assert set(m["losses_kj"]) == {"engine", "generator", "motor", "battery", "driveline", "friction_brake",
                                       "accessory"}
        fuel_kj = m["fuel_wh_per_km"] * m["distance_km"] * 3.6
        battery_kj = m["net_battery_wh_per_km"] * m["distance_km"] * 3.6
        net_kj = m["net_tractive_wh_per_km"] * m["distance_km"] * 3.6
        assert fuel_kj + battery_kj == pytest.approx(sum(m["losses_kj"].values()) + net_kj, rel=0.005)


@pytest.mark.slow
def test_genset_never_switches_within_30_s_of_its_last_switch(runs):
    switched = 0
    for key, r in runs.items():
        t = switch_times(r.history)
        switched += len(t)
        assert np.all(np.diff(t) >= 30.0 - 1e-6), (key, t)
        gcu = r.history["GCU.on"]  # the plant follows the command one frame later
        assert abs(np.count_nonzero(np.diff(gcu)) - len(t)) <= 1, key
    assert switched >= 8


@pytest.mark.slow
def test_strategies_differ_and_load_following_follows_the_load(runs):
    for car in CARS:
        thermo, follow = runs[car, "thermostatic", "udds"], runs[car, "load_following", "udds"]
        assert thermo.metrics["fuel_wh_per_km"] != pytest.approx(follow.metrics["fuel_wh_per_km"], rel=0.01)
        power = thermo.history["HVSC.genset_power_cmd_w"]
        on = thermo.history["HVSC.genset_on"] > 0
        best = load_vehicle(car).params  # thermostatic: one constant power (the bus demand is low on the UDDS)
        assert np.median(power[on]) == pytest.approx(np.max(power[on]), rel=0.02)
        lf = follow.history["HVSC.genset_power_cmd_w"][follow.history["HVSC.genset_on"] > 0]
        assert lf.min() >= 10e3 - 1.0
        assert best.hvsc.strategy == "thermostatic"
    us06 = runs["series-base", "load_following", "us06"].history   # what a 50 kW battery cannot give
    lf = us06["HVSC.genset_power_cmd_w"][us06["HVSC.genset_on"] > 0]
    assert lf.min() >= 10e3 - 1.0 and np.ptp(lf) > 10e3


@pytest.mark.slow
def test_thermostatic_runs_at_the_best_point_of_the_models(runs):
    from ecus.plant.genset import operating_line

    for car in CARS:
        p = load_vehicle(car).params
        line = operating_line(p.engine, p.generator)
        h = runs[car, "thermostatic", "udds"].history
        on = h["HVSC.genset_on"] > 0
        assert np.median(h["HVSC.genset_power_cmd_w"][on]) == pytest.approx(line.best_power_w)
        eff = -h["GCU.dc_w"] / np.maximum(h["GCU.fuel_w"], 1.0)
        assert np.median(eff[h["GCU.on"] > 0]) == pytest.approx(max(line.efficiency), rel=0.01)


@pytest.mark.slow
def test_no_strategy_burns_less_than_the_fuel_bound(runs):
    """The least fuel of the components from each run's start to its end SOC (ecus.fuel_bound) is at or
    below what both strategies burned, to the backward model's 2 % agreement with the bench."""
    for (car, strategy, cycle), r in runs.items():
        m = r.metrics
        seg = segment(Bench(load_vehicle(car)), cycle, 128.0 if cycle == "us06" else 333.0)
        bound = fuel_bound(load_vehicle(car).params, seg, m["soc_start"], m["soc_end"])
        burned = m["fuel_wh_per_km"] * m["distance_km"]
        assert bound["fuel_wh_per_km"] * bound["distance_km"] <= 1.02 * burned, (car, strategy, cycle)


def us06_run(end_s: float, label: str, overrides: dict | None = None):
    """series-base from 0.60 over the US06's first ``end_s`` s on the direct path; the band of the
    vehicle file applies to a cycle named ``us06`` only, so ``label`` chooses it or not."""
    bench = Bench(load_vehicle("series-base", {**(overrides or {}), "battery.initial_soc": 0.60}), bus=False)
    return bench.run(segment(bench, "us06", end_s, label))


BAND_ALONE = {"hvsc.genset.bands.us06.shortfall_assist": False}


@pytest.mark.slow
def test_the_us06_band_is_the_studys_and_switches_the_genset_within_it():
    """The study's ±3 % (7.1) around the 80 % → 40 % band's middle, on the US06 only: over its first 130 s
    (to the stop) the band alone starts the genset at or below 57 % and stops it only above 63 %,
    and the car follows the trace; the same trace under another name (the 40–80 % band, no
    shortfall rule) never starts it, the SOC sinks toward 40 % and the 50 kW battery alone falls behind."""
    g = load_vehicle("series-base").params.hvsc.genset
    assert (g.bands.us06.soc_on, g.bands.us06.soc_off) == (0.57, 0.63) and g.bands.udds is g.bands.hwfet is None
    assert not g.shortfall_assist and g.bands.us06.shortfall_assist
    banded = us06_run(130.0, "us06", BAND_ALONE)
    h = banded.history
    on, soc = h["HVSC.genset_on"], h["BMS.soc"]
    turns = np.nonzero(np.diff(on))[0] + 1
    ons, offs = turns[on[turns] > 0], turns[on[turns] == 0]
    assert len(ons) >= 2 and len(offs) >= 2
    assert np.all(soc[ons] <= 0.57) and np.all(soc[offs] > 0.63)
    assert 0.55 < soc.min() and soc.max() < 0.66
    assert banded.trace_misses == 0
    wide = us06_run(130.0, "us06-130")
    assert not np.any(wide.history["HVSC.genset_on"]) and wide.history["BMS.soc"].min() < 0.45
    assert wide.trace_misses > 0


@pytest.mark.slow
def test_the_us06_needs_the_shortfall_rule_beside_the_band():
    """Over the US06's first 250 s the band alone falls behind (the genset stops above 63 % while the
    motor asks for more than the battery's 50 kW); the default (band + shortfall rule) follows."""
    assert us06_run(250.0, "us06", BAND_ALONE).trace_misses > 0
    default = us06_run(250.0, "us06")
    assert default.trace_misses == 0 and abs(default.metrics["energy_balance_error_pct"]) < 0.5
    assert default.history["HVSC.genset_on"][-1] > 0


def test_the_remedies_are_reported_beside_the_default():
    """hil validate runs each variant's table: series-base's US06 band alone and the shortfall rule
    alone (the 40–80 % band on the US06 too); series-phev (no band, no rule) with the rule."""
    base = load_vehicle("series-base").validation_variants()
    assert base["US06 band alone"] == {"hvsc.genset.bands.us06.shortfall_assist": False}
    rule = load_vehicle("series-base", base["shortfall rule, no band"]).params.hvsc.genset.for_cycle("us06")
    assert (rule.soc_on, rule.soc_off, rule.shortfall_assist) == (0.40, 0.80, True)
    alone = load_vehicle("series-base", base["US06 band alone"]).params.hvsc.genset.for_cycle("us06")
    assert (alone.soc_on, alone.soc_off, alone.shortfall_assist) == (0.57, 0.63, False)
    assert load_vehicle("series-phev").validation_variants()["shortfall rule"] == {"hvsc.genset.shortfall_assist": True}


@pytest.mark.slow
def test_charge_balance_iteration_converges():
    vehicle = load_vehicle("series-base", {"hvsc.strategy": "load_following"})
    bench = Bench(vehicle, bus=False)  # the procedure, not the bus: the direct path
    cycle = segment(bench, "udds", 333.0)
    starts = []

    def run(soc):
        starts.append(soc)
        return vehicle._run_from(bench, cycle, soc)
    c = vehicle.params.hvsc.genset
    result, iterations = charge.charge_balanced(run, c.soc_on, c.soc_off, 0.6)
    m = result.metrics
    assert iterations == len(starts) <= 6 and iterations > 1
    assert abs(m["net_battery_wh_per_km"]) < 0.01 * m["fuel_wh_per_km"]
    assert m["soc_start"] == pytest.approx(starts[-1], abs=1e-4)


@pytest.mark.slow
def test_charge_depleting_sequence_reaches_the_floor():
    """A 2.125 kWh pack instead of 7.1 kWh (the same resistance; 1.7 kWh from the CD start, 90 %, to the
    CS floor, 10 %) empties within three repeats of the UDDS's first 333 s; then one CS repeat."""
    vehicle = load_vehicle("series-phev", small_pack(2.125))
    b = vehicle.params.battery
    assert (b.soc_max, vehicle.cd_floor()) == (0.90, 0.10)   # docs/vehicles.md: CD from 90 %, CS floor 10 %
    bench = Bench(vehicle, bus=False)  # the procedure, not the bus: the direct path
    cycle = segment(bench, "udds", 333.0)

    def run(soc):
        return vehicle._run_from(bench, cycle, soc)
    cd = charge.charge_depleting(run, b.soc_max, vehicle.cd_floor(), extra_repeats=1)
    assert cd.reached_floor and len(cd.repeats) == 4
    first = cd.repeats[0].metrics
    assert first["fuel_wh_per_km"] == 0.0 and first["soc_start"] == pytest.approx(0.90, abs=1e-4)
    # 90 % → 10 % of 2.125 kWh at most; without the shortfall rule the genset starts at the floor
    assert 0.8 * 1700.0 < cd.battery_dc_wh <= 1700.0 * 1.001
    third = cd.repeats[2].history
    end = int(np.argmax((third["BMS.soc"] <= 0.10) | (third["GCU.on"] > 0)))   # the end, in repeat 3
    distance_km = sum(r.metrics["distance_km"] for r in cd.repeats[:2]) + third["VDS.distance_m"][end] / 1000.0
    assert cd.cd_range_km == pytest.approx(distance_km)
    last = cd.repeats[-1].metrics
    assert last["fuel_wh_per_km"] > 0.0 and last["soc_lowest"] > 0.05
    m = cd.metrics(0.87, 648.0, 261.0)
    assert m["grid_ac_wh_per_km"] == pytest.approx(m["battery_dc_wh_per_km"] / 0.87)
    for r in cd.repeats:
        assert r.trace_misses == 0 and abs(r.metrics["energy_balance_error_pct"]) < 0.5


@pytest.mark.slow
def test_set_strategy_on_the_command_line(hil, tmp_path):
    """``--set hvsc.strategy=...`` reaches the HVSC: from just above the floor, up to 25 m/s and a minute's
    cruise (2 km), the two strategies' fuel differs by far more than 1 % (measured: 87 % and 95 %)."""
    cycle = tmp_path / "hill.csv"
    t = np.arange(0.0, 121.0)
    v = np.interp(t, [0, 5, 40, 100, 115, 120], [0, 0, 25, 25, 0, 0])
    cycle.write_text("time_s,speed_mps\n" + "".join(f"{a:g},{b:g}\n" for a, b in zip(t, v)))
    for car in CARS:
        floor = load_vehicle(car).params.hvsc.genset.soc_on
        out = {}
        for strategy in ("thermostatic", "load_following"):
            r = hil("run", car, "--cycle", cycle, "--set", f"hvsc.strategy={strategy}",
                    "--set", f"battery.initial_soc={floor + 0.01}", "--json", "--no-bus")
            assert r.code == 0, r.err
            out[strategy] = r.json()["metrics"]
        assert out["thermostatic"]["fuel_wh_per_km"] != pytest.approx(out["load_following"]["fuel_wh_per_km"],
                                                                     rel=0.01)


@pytest.mark.parametrize("setting,fragment", [
    ("hvsc.strategy=greedy", "hvsc.strategy: expected one of thermostatic, load_following, got 'greedy'"),
    ("hvsc.genset.soc_off=0.2", "hvsc.genset.soc_off: expected a value > 0.4, got 0.2"),
    ("generator.torque_max_nm=-1", "generator.torque_max_nm: expected a value > 0, got -1"),
    ("hvsc.genset.bands.us06.soc_off=0.5", "hvsc.genset.bands.us06.soc_off: expected a value > 0.57, got 0.5"),
    ("hvsc.genset.bands.us06.soc_on=1.5", "hvsc.genset.bands.us06.soc_on: expected a value <= 1, got 1.5"),
    ("hvsc.genset.bands.us06.soc_on=0.2",
     "hvsc.genset.bands.us06.soc_on: expected a value within the battery's window 0.35–0.85, got 0.2"),
    ("hvsc.genset.bands.us06.shortfall_assist=maybe", "hvsc.genset.bands.us06.shortfall_assist: expected bool"),
])
def test_bad_values_name_the_file_and_key(hil, setting, fragment):
    r = hil("run", "series-base", "--cycle", "udds", "--set", setting)
    assert r.code == 2 and r.err.startswith("hil: error: ") and "Traceback" not in r.err
    assert "series-base.yaml" in r.err and fragment in r.err, r.err


def test_strategy_is_not_for_the_electric_car(hil):
    r = hil("run", "bev", "--cycle", "udds", "--set", "hvsc.strategy=thermostatic")
    assert r.code == 2 and "hvsc" in r.err and "Traceback" not in r.err, r.err


@pytest.mark.slow
def test_plots_write_readable_pngs(hil, tmp_path):
    pytest.importorskip("matplotlib")
    from matplotlib.image import imread

    cycle = tmp_path / "short.csv"
    t = np.arange(0.0, 121.0)
    v = np.interp(t, [0, 5, 30, 90, 115, 120], [0, 0, 20, 20, 0, 0])
    cycle.write_text("time_s,speed_mps\n" + "".join(f"{a:g},{b:g}\n" for a, b in zip(t, v)))
    out = tmp_path / "series.png"
    r = hil("plot", "series-base", "--cycle", cycle, "--out", out, "--set", "battery.initial_soc=0.4")
    assert r.code == 0, r.err
    assert out.read_bytes()[:8] == PNG_SIGNATURE and imread(out).shape[0] > 1000

    vehicle = load_vehicle("series-phev", small_pack(0.6))
    bench = Bench(vehicle)
    j1711 = tmp_path / "j1711.png"
    runs = vehicle.plot_j1711(bench, j1711, str(cycle))
    assert runs.reached_floor and j1711.read_bytes()[:8] == PNG_SIGNATURE and imread(j1711).shape[0] > 800
