"""The results every vehicle derives from a run's history (``ecus/vehicles/metrics.py``): the table
helpers (per-cycle rows, the table layout, the combined figure), the trace misses, the wheel energies,
0–60 times, the electric side and the hybrid figures with their energy balance."""

import math

import numpy as np
import pytest

from ecus.plant.fuels import Energy, mpgge
from ecus.units import J_PER_WH, M_PER_S_PER_MPH
from ecus.vehicles.metrics import (TABLE_CYCLES, combine, cycle_rows, cycle_table, electric_side, final,
                                   hybrid_metrics, time_to_speed_s, trace_errors_m_per_s, trace_misses,
                                   wheel_metrics)


def test_cycle_rows_calls_the_row_once_per_table_cycle_in_order():
    calls = []
    rows = cycle_rows(lambda name: calls.append(name) or {"n": len(calls)})
    assert calls == ["udds", "hwfet", "us06"] == list(TABLE_CYCLES)
    assert list(rows) == calls
    assert [rows[c]["n"] for c in calls] == [1, 2, 3]


def test_cycle_table_lays_out_udds_hwfet_combined_us06():
    rows = {"us06": {"x": 3.0}, "hwfet": {"x": 2.0}, "udds": {"x": 1.0}, "extra": {"x": 9.0}}
    table = cycle_table(rows, {"x": 1.45})
    assert list(table) == ["udds", "hwfet", "combined", "us06"]
    assert table["udds"] is rows["udds"] and table["hwfet"] is rows["hwfet"] and table["us06"] is rows["us06"]
    assert table["combined"] == {"x": 1.45}


def test_a_table_from_rows_combines_55_udds_45_hwfet():
    rows = cycle_rows(lambda name: {"wh_per_km": {"udds": 100.0, "hwfet": 200.0, "us06": 1000.0}[name]})
    table = cycle_table(rows, combine(rows, ("wh_per_km",)))
    assert table["combined"]["wh_per_km"] == 0.55 * 100.0 + 0.45 * 200.0
    assert table["us06"]["wh_per_km"] == 1000.0


def _trace(speed, target):
    return {"VDS.speed_m_per_s": np.asarray(speed, float), "DRIVER.cycle_speed_m_per_s": np.asarray(target, float)}


def test_trace_errors_compare_each_speed_with_the_next_samples_target():
    """VDS's snapshot at tick k is the speed at tick k+1: speed k against target k+1."""
    history = _trace([0.0, 1.0, 2.0, 9.0], [5.0, 0.0, 1.0, 2.0])
    assert trace_errors_m_per_s(history).tolist() == [0.0, 0.0, 0.0]


def test_trace_misses_count_samples_more_than_2_mph_off_and_the_largest_error_in_mph():
    two_mph = 2.0 * M_PER_S_PER_MPH
    # errors (speed k against target k+1): 0, exactly 2 mph, 2.02 mph, 15 m/s
    history = _trace([0.0, 0.0, 10.0, 10.0, 0.0], [9.0, 0.0, two_mph, 10.0 - 1.01 * two_mph, 25.0])
    misses, worst_mph = trace_misses(history)
    assert misses == 2  # exactly 2 mph is no miss
    assert worst_mph == pytest.approx(15.0 / M_PER_S_PER_MPH)


def test_final_is_the_last_sample():
    assert final({"x": np.array([1.0, 2.0, 7.5])}, "x") == 7.5


def _wheels(distance_m, pos_j, neg_j):
    return {"VDS.distance_m": np.array([0.0, distance_m]), "VDS.wheel_pos_j": np.array([0.0, pos_j]),
            "VDS.wheel_neg_j": np.array([0.0, neg_j])}


def test_wheel_metrics_are_the_accumulators_per_km():
    m = wheel_metrics(_wheels(2000.0, 3.6e6, -1.8e6))
    assert m == {"distance_km": 2.0, "net_tractive_wh_per_km": 250.0, "positive_wh_per_km": 500.0,
                 "braking_wh_per_km": -250.0}


def test_a_car_that_did_not_move_has_nan_distance_and_per_km_figures():
    m = wheel_metrics(_wheels(0.0, 0.0, 0.0))
    assert all(math.isnan(v) for v in m.values())


def _launch(speeds, dt=0.1):
    return {"t_s": np.arange(len(speeds)) * dt, "VDS.speed_m_per_s": np.asarray(speeds, float)}


def test_time_to_speed_interpolates_between_samples_one_tick_late():
    # snapshot k is the speed at t_k + dt: 10 m/s is reached halfway between 0.2 s and 0.3 s (+ 0.1 s)
    assert time_to_speed_s(_launch([0.0, 4.0, 8.0, 12.0]), 10.0) == pytest.approx(0.35)


def test_time_to_speed_at_the_first_sample_and_never():
    assert time_to_speed_s(_launch([20.0, 21.0]), 10.0) == pytest.approx(0.1)
    assert time_to_speed_s(_launch([0.0, 1.0, 2.0]), 10.0) is None


def _electric(internal_j=7.2e6, soc=(0.8, 0.6, 0.7)):
    ends = {"BMS.internal_j": internal_j, "MCU.loss_j": 1000.0, "BMS.loss_j": 2000.0, "TCM.input_j": 9000.0,
            "TCM.output_j": 6000.0, "VDS.brake_j": 4000.0, "BMS.accessory_j": 5000.0, "BMS.over_limit_j": 36.0}
    history = {k: np.array([0.0, v]) for k, v in ends.items()}
    history["BMS.soc"] = np.array(soc)
    return history


def test_the_electric_side_per_km_soc_and_losses():
    m, losses = electric_side(_electric(), km=4.0)
    assert m == {"net_battery_wh_per_km": 500.0, "battery_dc_wh_per_km": 500.0, "soc_start": 0.8, "soc_end": 0.7,
                 "soc_lowest": 0.6, "bms_over_limit_wh": 0.01}
    assert losses == {"motor": 1.0, "battery": 2.0, "driveline": 3.0, "friction_brake": 4.0, "accessory": 5.0}


FUEL = Energy("test fuel", 300.0, 0.0, 0.0, lhv_wh_per_kg=12000.0, density_kg_per_l=0.75)


def _hybrid(fuel_j, internal_j, net_j, km=10.0):
    history = _electric(internal_j=internal_j)
    m = {"distance_km": km, "net_tractive_wh_per_km": net_j / J_PER_WH / km,
         "positive_wh_per_km": 1.5 * net_j / J_PER_WH / km}
    return hybrid_metrics(history, m, fuel_j, shaft_j=0.3 * fuel_j, fuel_losses_kj={"engine": 100.0}, fuel=FUEL)


def test_hybrid_figures_per_km_and_efficiencies():
    h = _hybrid(fuel_j=36e6, internal_j=3.6e6, net_j=9e6)
    assert h["fuel_wh_per_km"] == 1000.0 and h["mpgge"] == mpgge(1000.0)
    assert h["wtw_ghg_g_per_km"] == 300.0
    assert h["avg_engine_eff_pct"] == pytest.approx(30.0)
    assert h["charge_balance_pct"] == pytest.approx(10.0)  # net battery 100 Wh/km over fuel 1000
    # E_in = fuel + the battery energy drawn
    assert h["road_load_powertrain_eff_pct"] == pytest.approx(100.0 * 250.0 / 1100.0)
    assert h["propel_powertrain_eff_pct"] == pytest.approx(100.0 * 375.0 / 1100.0)
    assert h["losses_kj"] == {"engine": 100.0, "motor": 1.0, "battery": 2.0, "driveline": 3.0,
                              "friction_brake": 4.0, "accessory": 5.0}


def test_a_charging_battery_is_no_input_energy():
    h = _hybrid(fuel_j=36e6, internal_j=-3.6e6, net_j=9e6)
    assert h["road_load_powertrain_eff_pct"] == pytest.approx(25.0)


@pytest.mark.parametrize("internal_j", [3.6e6, -3.6e6], ids=["discharging", "charging"])
def test_the_energy_balance_error_closes_to_zero_when_losses_account_for_everything(internal_j):
    """fuel + net battery − losses − net tractive, over fuel + |net battery| (%)."""
    fuel_j = 36e6
    losses_j = 1000.0 * (100.0 + 1.0 + 2.0 + 3.0 + 4.0 + 5.0)
    h = _hybrid(fuel_j, internal_j, net_j=fuel_j + internal_j - losses_j)
    assert h["energy_balance_error_pct"] == pytest.approx(0.0, abs=1e-9)
    off = _hybrid(fuel_j, internal_j, net_j=fuel_j + internal_j - losses_j - 0.01 * (fuel_j + abs(internal_j)))
    assert off["energy_balance_error_pct"] == pytest.approx(1.0)


def test_no_fuel_burnt_gives_null_fuel_figures():
    h = _hybrid(fuel_j=0.0, internal_j=3.6e6, net_j=3e6)
    assert h["mpgge"] is None and h["range_km"] is None and h["avg_engine_eff_pct"] is None
    assert h["charge_balance_pct"] is None and h["fuel_wh_per_km"] == 0.0
