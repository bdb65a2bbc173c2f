"""The parallel hybrids on the bench: trace, energy balance and losses, the modes on the bus and in the
history, mode 5 only after 5 s of braking, the engine's 10 kW floor, the belted machine, charge
depletion, the plot, bad input.

The full tables take minutes (`hil table pttr-hev` about 2 min with --no-bus, `pttr-phev` several);
docs/validation.md has them. Here the cars run short segments of the study's cycles.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecus.fuel_bound import fuel_bound
from ecus.fuel_bound import parallel as parallel_bound
from ecus.plant.glider import interval_power
from ecus.vehicles import Catalog, VehicleFileError, charge
from ecus.vehicles.loader import load_file
from hil.cycles import Cycle, truncate
from hil.runtime.runner import Bench
from hil.vehicles import Vehicle, load_vehicle

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
LOSSES = {"engine", "generator", "motor", "battery", "driveline", "friction_brake", "accessory"}


def segment(bench: Bench, name: str, end_s: float):
    c = bench.cycle(name)
    keep = c.time_s <= end_s
    return bench.make_cycle(f"{name}-{end_s:g}" if name == "udds" else name, c.time_s[keep], c.speed_m_per_s[keep])


def run_from(car: str, cycle: str, end_s: float, soc: float, bus: bool = True, overrides: dict | None = None):
    bench = Bench(load_vehicle(car, {**(overrides or {}), "battery.initial_soc": soc}), bus=bus)
    return bench.run(segment(bench, cycle, end_s))


@pytest.fixture(scope="module")
def runs():
    """Each once: pttr-hev on the bus from the SOC band's floor on a UDDS stretch and the US06's first
    hill (SOC high: modes 1 and 4); on the direct path (which tests/hil/runtime/test_direct.py holds to
    the bus path), pttr-phev charged and parallel-bas mid-band."""
    return {("pttr-hev", "udds"): run_from("pttr-hev", "udds", 333.0, 0.51),
            ("pttr-hev", "us06"): run_from("pttr-hev", "us06", 128.0, 0.7),
            ("pttr-phev", "udds"): run_from("pttr-phev", "udds", 333.0, 0.95, bus=False),
            ("parallel-bas", "udds"): run_from("parallel-bas", "udds", 333.0, 0.55, bus=False)}


@pytest.mark.slow
def test_runs_follow_the_trace_and_balance_energy(runs):
    for key, r in runs.items():
        m = r.metrics
        assert r.trace_misses == 0, (key, m["max_speed_error_mph"])
        assert abs(m["energy_balance_error_pct"]) < 0.5, key
        assert set(m["losses_kj"]) == LOSSES and m["losses_kj"]["generator"] == 0.0
        km3 = m["distance_km"] * 3.6
        fuel_kj, battery_kj = m["fuel_wh_per_km"] * km3, m["net_battery_wh_per_km"] * km3
        assert fuel_kj + battery_kj == pytest.approx(sum(m["losses_kj"].values())
                                                     + m["net_tractive_wh_per_km"] * km3, rel=0.005)
        assert all(v >= 0.0 for v in m["losses_kj"].values()), key


@pytest.mark.slow
def test_the_mode_is_a_column_and_its_shares_add_up(runs):
    seen = set()
    for key, r in runs.items():
        shares = r.metrics["mode_share_pct"]
        assert set(shares) == {"1", "2", "3", "4", "5"} and sum(shares.values()) == pytest.approx(100.0)
        modes = r.history["HVSC.mode"]
        assert set(np.unique(modes)) <= {1.0, 2.0, 3.0, 4.0, 5.0}
        assert shares["5"] == pytest.approx(100.0 * np.mean(modes == 5))
        seen |= {int(k) for k, v in shares.items() if v > 0.0}
    assert seen == {1, 2, 3, 4, 5}
    hev = runs["pttr-hev", "udds"].metrics["mode_share_pct"]
    assert hev["1"] > 10.0 and hev["2"] > 10.0 and hev["5"] > 10.0     # SOC crosses the band: both modes
    phev = runs["pttr-phev", "udds"]
    m = phev.metrics   # charged: charge depleting, the engine at most for a moment (a launch the machine
    # alone cannot give: mode 4, then mode 2 while its 30 s timer runs until the full pack takes no surplus)
    shares = m["mode_share_pct"]
    assert shares["3"] == 0.0 and shares["2"] + shares["4"] < 0.1
    assert m["fuel_wh_per_km"] < 0.01 * m["battery_dc_wh_per_km"]


@pytest.mark.slow
def test_mode_5_follows_5_s_of_braking_only(runs):
    for key, r in runs.items():
        h = r.history
        five = h["HVSC.mode"] == 5
        assert np.all(h["HVSC.braking_s"][five] > 5.0), key
        long_braking = h["HVSC.braking_s"] > 5.0 + 1e-6
        assert np.all(five[long_braking]), key
        assert np.all(h["HVSC.engine_on"][five] == 0.0), key


@pytest.mark.slow
def test_the_engine_never_runs_below_10_kw_when_on(runs):
    """The ECM's own record: whenever it burns fuel its shaft power is at least 10 kW (the through-the-road
    cars; a belted car's engine follows the demand while its launch device slips)."""
    checked = 0
    for key, r in runs.items():
        if key[0] == "parallel-bas":
            continue
        h = r.history
        on = h["ECM.speed_rad_per_s"] > 0.0
        checked += int(np.count_nonzero(on))
        power = h["ECM.torque_nm"][on] * h["ECM.speed_rad_per_s"][on]
        assert power.min(initial=np.inf) >= 10_000.0, key
    assert checked > 5000


@pytest.mark.slow
def test_the_belted_machine_turns_with_the_engine(runs):
    h = runs["parallel-bas", "udds"].history
    belt = load_vehicle("parallel-bas").params.parallel.belt_ratio
    assert np.allclose(h["MCU.speed_rad_per_s"][1:], belt * h["ECM.speed_rad_per_s"][:-1], rtol=1e-3, atol=0.5)
    engine_off = h["ECM.speed_rad_per_s"] == 0.0
    assert np.any(engine_off) and np.all(h["MCU.torque_nm"][1:][engine_off[:-1]] == 0.0)   # start/stop
    assert h["MCU.mech_neg_j"][-1] < 0.0 and h["MCU.mech_pos_j"][-1] > 0.0                 # regen and assist


@pytest.mark.slow
def test_the_fuel_bound_agrees_with_the_bench_and_lies_below_its_hvsc(runs):
    """The backward least-fuel model (ecus.fuel_bound) against the forward runs on the same segments,
    from the same start to the same end SOC: the electric drive's battery energy agrees to 2 % (the
    1 s intervals and the driver's trace against the exact trace); the rule-based HVSC's charging
    through the road costs fuel the optimum does not burn."""
    hev, phev = runs[("pttr-hev", "udds")], runs[("pttr-phev", "udds")]
    seg = segment(Bench(load_vehicle("pttr-hev")), "udds", 333.0)
    p = load_vehicle("pttr-phev").params
    dt, v, force, _ = interval_power(p.glider, seg.time_s, seg.speed_m_per_s, seg.grade)
    steps, short = parallel_bound.cycle_options(p, seg.name, dt, v, force)
    electric_dsoc = sum(o.dsoc[o.fuel_j == 0.0].max() if f < 0.0 else o.dsoc[o.fuel_j == 0.0][0]
                        for o, f in zip(steps, force))
    drawn = phev.metrics["soc_start"] - phev.metrics["soc_end"]
    fuel_wh = phev.metrics["fuel_wh_per_km"] * phev.metrics["distance_km"]
    assert short == 0 and fuel_wh < 0.01 * drawn * 7100.0  # the charged plug-in drove on its 7.1 kWh
    assert -electric_dsoc == pytest.approx(drawn, rel=0.02)
    m = hev.metrics
    bound = fuel_bound(load_vehicle("pttr-hev").params, seg, m["soc_start"], m["soc_end"])
    assert bound["soc_end"] >= m["soc_end"]
    assert bound["fuel_wh_per_km"] * bound["distance_km"] < 0.95 * m["fuel_wh_per_km"] * m["distance_km"]


@pytest.mark.slow
def test_ecms_follows_the_trace_near_the_least_fuel():
    """``parallel.strategy: ecms`` on the UDDS stretch: no trace miss, energy balance, the 10 kW floor,
    the engine off whenever braking; its fuel within 5 % of the least fuel from the same start to the
    same end SOC (measured: 1 % below it, inside the backward model's 2 % agreement with the bench)."""
    r = run_from("pttr-hev", "udds", 333.0, 0.51, bus=False, overrides={"parallel.strategy": "ecms"})
    m, h = r.metrics, r.history
    assert r.trace_misses == 0 and abs(m["energy_balance_error_pct"]) < 0.5
    burning = h["ECM.speed_rad_per_s"] > 0.0
    assert (h["ECM.torque_nm"][burning] * h["ECM.speed_rad_per_s"][burning]).min() >= 10_000.0
    braking = h["HVSC.braking_s"] > 0.0
    assert braking.any() and np.all(h["HVSC.mode"][braking] == 5) and not h["HVSC.engine_on"][braking].any()
    seg = segment(Bench(load_vehicle("pttr-hev")), "udds", 333.0)
    bound = fuel_bound(load_vehicle("pttr-hev").params, seg, m["soc_start"], m["soc_end"])
    assert m["fuel_wh_per_km"] * m["distance_km"] < 1.05 * bound["fuel_wh_per_km"] * bound["distance_km"]


@pytest.fixture(scope="module")
def direct_us06():
    return run_from("pttr-hev", "us06", 128.0, 0.7, bus=False)


def drawn_wh_per_km(m) -> float:
    return m["fuel_wh_per_km"] + m["net_battery_wh_per_km"]


@pytest.mark.slow
def test_the_direct_path_gives_the_bus_path_results(runs, direct_us06):
    """The energy drawn (fuel + battery) and the mode shares agree; the split between fuel and battery
    does not to 0.5 % any more (the next test)."""
    d, b = direct_us06.metrics, runs["pttr-hev", "us06"].metrics
    assert drawn_wh_per_km(d) == pytest.approx(drawn_wh_per_km(b), rel=0.005)
    assert d["mode_share_pct"]["4"] == pytest.approx(b["mode_share_pct"]["4"], abs=1.0)


@pytest.mark.slow
def test_the_direct_path_gives_the_bus_path_fuel(runs, direct_us06):
    """Was a known gap (the bus path's one-frame-late demand switched modes 1/4 more often, fuel 0.8 % apart);
    with the DBC's phases the plant sees the HVSC's commands in the same period: 0.37 % apart."""
    assert direct_us06.metrics["fuel_wh_per_km"] == pytest.approx(runs["pttr-hev", "us06"].metrics["fuel_wh_per_km"],
                                                                  rel=0.005)


class FirstSecondsBench(Bench):
    """A bench whose named cycles are their first ``end_s`` seconds (the same name: the same parameters)."""

    def __init__(self, vehicle: Vehicle, end_s: float, bus: bool = True) -> None:
        super().__init__(vehicle, bus=bus)
        self.end_s = end_s

    def cycle(self, name: str) -> Cycle:
        return truncate(super().cycle(name), self.end_s)


@pytest.mark.slow
def test_charge_depleting_runs_electrically_to_the_floor():
    """pttr-phev with a 1 kWh pack (the same resistance), the HWFET's first 400 s repeated: CD until the CS
    floor (at 254 s), the engine's fuel counted (none: without a high-demand state the engine is only used
    in CS, the study's 9.3), then a CS repeat."""
    vehicle = load_vehicle("pttr-phev", {"battery.energy_kwh": 1.0, "battery.r_int_ohm_kwh": 1.2 / 7.1})
    bench = FirstSecondsBench(vehicle, 400.0, bus=False)
    runs = vehicle.charge_depleting_runs(bench, "hwfet", extra_repeats=1)
    floor = vehicle.params.parallel.soc_low
    assert runs.reached_floor and floor == vehicle.cd_floor()
    first = runs.repeats[0].history
    end = int(np.argmax((first["BMS.soc"] <= floor) | (first["HVSC.soc_low"] > 0.0)))
    assert 0 < end and first["t_s"][end] < 340.0   # the floor, and a minute of CS, within the first repeat
    assert runs.cd_range_km == pytest.approx(first["VDS.distance_m"][end] / 1000.0)
    assert runs.fuel_wh == pytest.approx(first["ECM.fuel_j"][end] / 3600.0) == 0.0
    m = runs.metrics(0.87, 648.0, 261.0)
    assert m["grid_ac_wh_per_km"] == pytest.approx(m["battery_dc_wh_per_km"] / 0.87)
    assert runs.repeats[-1].metrics["fuel_wh_per_km"] > 0.0    # then charge sustaining
    assert 0.0 < charge.utility_factor(runs.cd_range_km) < 0.1


@pytest.mark.slow
def test_plot_draws_modes_on_the_engine_map(tmp_path, runs):
    pytest.importorskip("matplotlib")
    from matplotlib.image import imread

    out = tmp_path / "pttr.png"
    load_vehicle("pttr-hev").plot(runs["pttr-hev", "udds"], out)
    assert out.read_bytes()[:8] == PNG_SIGNATURE and imread(out).shape[0] > 1000


@pytest.mark.parametrize("edit,fragment", [
    (("coupling: rear_axle", "coupling: front"), "parallel.coupling: expected one of rear_axle, engine_belt"),
    (("  soc_high: 0.60", "  soc_high: 0.40"), "parallel.soc_high: expected a value"),
    (("    hwfet: 20.0\n", ""), "missing key parallel.demand_high_kw.hwfet"),
    (("  soc_low: 0.50", "  soc_low: 0.50\n  soc_mid: 0.55"), "unknown key parallel.soc_mid"),
    (("    us06: 10.0", "    us06: fast"), "parallel.demand_high_kw.us06: expected float, got 'fast'"),
])
def test_bad_parallel_files_name_the_file_and_key(tmp_path, edit, fragment):
    src = Catalog().directory / "pttr-hev.yaml"
    text = src.read_text()
    assert edit[0] in text
    bad = tmp_path / "pttr-hev.yaml"
    bad.write_text(text.replace(edit[0], edit[1]))
    from ecus.vehicles.params import VehicleParams
    with pytest.raises(VehicleFileError) as err:
        load_file(VehicleParams, bad)
    assert str(bad) in str(err.value) and fragment in str(err.value), str(err.value)


def test_a_rear_axle_car_needs_its_reducer(tmp_path):
    text = (Catalog().directory / "pttr-hev.yaml").read_text()
    start = text.index("reducer:")
    bad = tmp_path / "pttr-hev.yaml"
    bad.write_text(text[:start] + text[text.index("battery:"):])
    with pytest.raises(VehicleFileError, match="reducer: missing section"):
        Catalog(tmp_path).params("pttr-hev")


@pytest.mark.slow
def test_j1711_plot_of_the_plug_in(tmp_path):
    pytest.importorskip("matplotlib")
    vehicle = load_vehicle("pttr-phev", {"battery.energy_kwh": 0.5, "battery.r_int_ohm_kwh": 1.2 * 0.5 / 7.1})
    bench = Bench(vehicle, bus=False)
    cycle = tmp_path / "short.csv"   # 2 km: up to 20 m/s, a minute's cruise, a stop
    t = np.arange(0.0, 121.0)
    v = np.interp(t, [0, 5, 30, 90, 115, 120], [0, 0, 20, 20, 0, 0])
    cycle.write_text("time_s,speed_mps\n" + "".join(f"{a:g},{b:g}\n" for a, b in zip(t, v)))
    out = tmp_path / "j1711.png"
    runs = vehicle.plot_j1711(bench, out, str(cycle))
    assert len(runs.repeats) >= 2
    assert runs.reached_floor and out.read_bytes()[:8] == PNG_SIGNATURE


def test_a_lost_input_reaches_the_safe_state_and_recovers(bench, faults):
    """Input monitoring: MCU_Limits lost → SafeState, neither engine nor machine torque, then Ready again."""
    bench.load("pttr-hev", pedals=[(0.0, 30.0, 0.0), (3.0, 30.0, 0.0)])
    faults.add("drop:MCU_Limits@1s+0.5s")
    [entry] = faults.report
    assert entry["state"] == "SafeState" and entry["diag_code"] >> 8 == 0x10, entry
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq", at_s=0.95) > 5.0
    t_det = 1.0 + entry["entered_ms"] / 1e3
    bench.advance(t_det + 0.02)
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq") == 0.0
    assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") == 0.0
    bench.advance(t_det + 0.15)                           # HVSC_Status goes out every 100 ms
    assert bench.signal("HVSC_Status.HvscState") == 3
    assert entry["recovered_s"] is not None
    bench.advance(entry["recovered_s"] + 0.02)
    assert bench.signal("HVSC_MotorCmd.MotorTorqueReq") > 5.0


def test_the_rule_before_the_revision_and_ecms_are_validation_variants():
    """Five modes by default; the demand-assist rule (every car) and ECMS (through the road) reported beside."""
    for name in ("pttr-hev", "pttr-phev", "parallel-bas"):
        vehicle = load_vehicle(name)
        assert vehicle.params.parallel.strategy == "five_modes"
        variants = vehicle.validation_variants()
        assert variants["demand assist"] == {"parallel.strategy": "demand_assist"}
        assert ("ECMS" in variants) == (name != "parallel-bas")


def test_the_search_after_a_scan_without_a_sign_change_does_not_rerun_its_midpoint():
    """Every start of the band charges (parallel-bas on the UDDS): the search over the window begins at
    the band's middle, a scan point; it is run once, and the count of runs asked for is unchanged."""
    from types import SimpleNamespace
    vehicle = load_vehicle("pttr-hev")
    starts = []

    def charges_to_the_top(soc: float):
        starts.append(soc)
        h = 0.9 - soc
        return SimpleNamespace(cycle="udds", metrics={"soc_start": soc, "soc_end": 0.9, "fuel_wh_per_km": 400.0,
                                                      "net_battery_wh_per_km": -1000.0 * h})
    vehicle._runner = lambda bench, name: charges_to_the_top
    result = vehicle.charge_balanced_run(None, "udds")
    assert result.metrics["soc_start"] == 0.9 and result.metrics["charge_balance_iterations"] == 4
    assert starts == [0.55, 0.6, 0.9]


def _gaining(starts: list, root: float, slope: float = 0.5):
    """A run whose SOC gain falls linearly with its start, zero at ``root`` (net battery ∝ −gain)."""
    from types import SimpleNamespace

    def run(soc: float):
        starts.append(soc)
        h = slope * (root - soc)
        return SimpleNamespace(cycle="udds", metrics={"soc_start": soc, "soc_end": soc + h, "fuel_wh_per_km": 400.0,
                                                      "net_battery_wh_per_km": -1000.0 * h})
    return run


@pytest.mark.parametrize("root, chosen, runs", [
    (0.575, 0.575, [0.55, 0.6, 0.575]),          # the fourth scan start balances: three runs, not four
    (0.525, 0.525, [0.55, 0.525, 0.5]),          # the second: the first is run to know it charges
    (0.5, 0.5, [0.55, 0.525, 0.5]),              # the first start balances
])
def test_the_scan_is_bisected_to_its_first_balanced_start(root, chosen, runs):
    """The first scan start (in SOC order) within the tolerance, found in about log2(5) runs."""
    vehicle, starts = load_vehicle("pttr-hev"), []
    vehicle._runner = lambda bench, name: _gaining(starts, root)
    result = vehicle.charge_balanced_run(None, "udds")
    assert result.metrics["soc_start"] == chosen and starts == runs
    assert result.metrics["charge_balance_iterations"] == len(runs)


def test_between_two_scan_starts_the_search_refines_their_bracket():
    """No scan start balances: the pair around the sign change brackets the search, whose first start
    is their secant (here the root itself)."""
    vehicle, starts = load_vehicle("pttr-hev"), []
    vehicle._runner = lambda bench, name: _gaining(starts, 0.53, slope=2.0)
    result = vehicle.charge_balanced_run(None, "udds")
    assert starts == [0.55, 0.525, 0.53] and result.metrics["soc_start"] == 0.53
