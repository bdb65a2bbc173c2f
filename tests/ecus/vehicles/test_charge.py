"""The charge-depleting sequence's end (ecus/vehicles/charge.py): the floor, or the first charge-sustaining
repeat of a blended strategy (SAE J1711), else ``max_repeats``."""

from types import SimpleNamespace

from ecus.units import J_PER_WH
from ecus.vehicles import charge

KM = 12.0             # each repeat's distance
FLOOR = 0.10


def _repeat(soc_start: float, soc_end: float, battery_wh: float, fuel_wh: float):
    """One repeat's result: a history of two samples (start, end) and its metrics."""
    history = {"BMS.soc": [soc_start, soc_end], "VDS.distance_m": [0.0, KM * 1000.0],
               "BMS.internal_j": [0.0, battery_wh * J_PER_WH], "GCU.on": [0.0, 0.0],
               "GCU.fuel_j": [0.0, fuel_wh * J_PER_WH]}
    metrics = {"soc_start": soc_start, "soc_end": soc_end, "fuel_wh_per_km": fuel_wh / KM,
               "net_battery_wh_per_km": battery_wh / KM, "energy_balance_error_pct": 0.0}
    return SimpleNamespace(history=history, metrics=metrics)


def blended(soc: float):
    """Electric down to 0.15, then the engine holds the SOC at 0.12 (as pttr-phev's ECMS HVSC does)."""
    if soc > 0.15:
        return _repeat(soc, soc - 0.25 if soc - 0.25 > 0.15 else 0.15, 1900.0, 1.0)
    if soc > 0.1201:
        return _repeat(soc, 0.12, 200.0, 4000.0)
    return _repeat(soc, 0.12, 2.0, 5000.0)


def depleting(soc: float):
    """Electric all the way: the SOC falls 0.3 a repeat, through the floor."""
    return _repeat(soc, soc - 0.3, 2000.0, 0.0)


def test_a_blended_strategy_ends_before_its_first_charge_sustaining_repeat():
    runs = charge.charge_depleting(blended, 0.95, FLOOR, on_column=None)
    # 0.95 → 0.70 → 0.45 → 0.20 → 0.15 (electric), → 0.12 (transition), then charge sustaining
    assert runs.end == "charge sustaining" and not runs.reached_floor
    assert len(runs.repeats) == 6
    assert runs.cd_range_km == 5 * KM                     # the CS repeat is not in the CD range
    assert runs.fuel_wh == 4 * 1.0 + 4000.0 and runs.battery_dc_wh == 4 * 1900.0 + 200.0
    assert runs.metrics(0.87, 648.0, 300.0)["cd_end"] == "charge sustaining"


def test_the_charge_sustaining_repeat_is_the_first_of_the_extra_ones():
    assert len(charge.charge_depleting(blended, 0.95, FLOOR, extra_repeats=1, on_column=None).repeats) == 6
    assert len(charge.charge_depleting(blended, 0.95, FLOOR, extra_repeats=2, on_column=None).repeats) == 7


def test_a_sequence_that_reaches_the_floor_ends_there():
    runs = charge.charge_depleting(depleting, 0.95, FLOOR, extra_repeats=1, on_column=None)
    assert runs.end == "floor" and runs.reached_floor
    assert len(runs.repeats) == 4                          # 0.95, 0.65, 0.35 → 0.05 (floor), + 1 extra
    assert runs.cd_range_km == 3 * KM                      # the floor is at the last sample of the third


def test_neither_end_stops_at_max_repeats():
    runs = charge.charge_depleting(lambda soc: _repeat(soc, soc, 50.0, 1000.0), 0.95, FLOOR,
                                   max_repeats=5, on_column=None)
    assert runs.end == "" and len(runs.repeats) == 5 and runs.metrics(0.87, 648.0, 300.0)["cd_end"] is None


def test_a_search_that_comes_back_to_a_start_does_not_run_it_again():
    """A car that discharges from every start: the search clips to the window's bottom and stays there;
    the count of runs asked for is the same, the start is run once."""
    starts = []

    def discharging(soc: float):
        starts.append(soc)
        return _repeat(soc, soc - 0.2, 300.0, 1000.0)

    result, iterations = charge.charge_balanced(discharging, 0.3, 0.9, 0.5)
    assert iterations == charge.MAX_ITERATIONS and result.metrics["soc_start"] == 0.5  # the first of equals
    assert starts == [0.5, 0.3]


def test_remembered_runs_each_start_once_and_returns_the_same_result():
    calls = []
    run = charge.remembered(lambda soc: calls.append(soc) or _repeat(soc, soc, 0.0, 100.0))
    first = run(0.55)
    assert run(0.55) is first and run(0.6) is not first
    assert calls == [0.55, 0.6]
