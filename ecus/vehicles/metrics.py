"""Results of a run from its history (docs/models.md §9), shared by every vehicle kind."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from typing import TypeVar

import numpy as np

from ecus.plant.fuels import Energy, mpgge, tank_range_km, wtw_ghg_g_per_km
from ecus.units import J_PER_WH, M_PER_S_PER_MPH

TABLE_CYCLES = ("udds", "hwfet", "us06")
COMBINED_WEIGHTS = {"udds": 0.55, "hwfet": 0.45}
TRACE_MISS_M_PER_S = 2.0 * M_PER_S_PER_MPH

Row = TypeVar("Row")


def cycle_rows(row: Callable[[str], Row]) -> dict[str, Row]:
    """``row(name)`` of each of the ``TABLE_CYCLES``, by cycle name, in that order."""
    return {name: row(name) for name in TABLE_CYCLES}


def cycle_table(rows: Mapping[str, Mapping], combined: Mapping) -> dict:
    """A table's per-cycle part: UDDS, HWFET, their ``combined`` figure, then US06."""
    return {"udds": rows["udds"], "hwfet": rows["hwfet"], "combined": combined, "us06": rows["us06"]}


def combine(rows: Mapping[str, Mapping[str, float]], keys: Iterable[str]) -> dict[str, float]:
    """The study's combined figure: 55 % UDDS + 45 % HWFET, per-km quantities weighted linearly."""
    return {k: sum(w * rows[c][k] for c, w in COMBINED_WEIGHTS.items()) for k in keys}


def trace_errors_m_per_s(history: Mapping[str, np.ndarray]) -> np.ndarray:
    """|v − v_cycle| per sample. VDS's snapshot at tick k is the speed at tick k+1, hence the shift."""
    v = history["VDS.speed_m_per_s"][:-1]
    target = history["DRIVER.cycle_speed_m_per_s"][1:]
    return np.abs(v - target)


def trace_misses(history: Mapping[str, np.ndarray]) -> tuple[int, float]:
    """Samples more than 2 mph off the cycle, and the largest error (mph)."""
    errors = trace_errors_m_per_s(history)
    return int(np.count_nonzero(errors > TRACE_MISS_M_PER_S)), float(errors.max() / M_PER_S_PER_MPH)


def final(history: Mapping[str, np.ndarray], column: str) -> float:
    return float(history[column][-1])


def wheel_metrics(history: Mapping[str, np.ndarray]) -> dict[str, float]:
    """Distance and wheel energies of a forward run, from the VDS accumulators. A car that did not
    move has NaN distance, so every per-km figure derived from it is NaN too (the bench reports
    them as null)."""
    km = final(history, "VDS.distance_m") / 1000.0
    if km <= 0.0:
        km = math.nan
    pos, neg = final(history, "VDS.wheel_pos_j"), final(history, "VDS.wheel_neg_j")
    return {"distance_km": km,
            "net_tractive_wh_per_km": (pos + neg) / J_PER_WH / km,
            "positive_wh_per_km": pos / J_PER_WH / km,
            "braking_wh_per_km": neg / J_PER_WH / km}


def time_to_speed_s(history: Mapping[str, np.ndarray], speed_m_per_s: float) -> float | None:
    """First time the vehicle reaches ``speed_m_per_s`` (linear between samples), None if never."""
    t = history["t_s"] + (history["t_s"][1] - history["t_s"][0])  # VDS snapshot k is the speed at k+1
    v = history["VDS.speed_m_per_s"]
    above = np.nonzero(v >= speed_m_per_s)[0]
    if not len(above):
        return None
    i = int(above[0])
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (speed_m_per_s - v[i - 1]) / (v[i] - v[i - 1]) * (t[i] - t[i - 1]))


def electric_side(history: Mapping[str, np.ndarray], km: float) -> tuple[dict, dict[str, float]]:
    """The battery-and-traction-motor results every electrified car shares: ``(metrics, losses_kj)``.

    Metrics: the net internal battery energy (Wh/km, + = discharged) as ``net_battery_wh_per_km`` and
    ``battery_dc_wh_per_km``, the SOC at the start, end and lowest, the energy the BMS clipped
    (``bms_over_limit_wh``). Losses (kJ): ``motor`` (MCU), ``battery``, ``driveline`` (the TCM's input
    less output), ``friction_brake`` (VDS) and the DC/DC ``accessory`` load.
    """
    internal = final(history, "BMS.internal_j") / J_PER_WH / km
    soc = history["BMS.soc"]
    losses_kj = {"motor": final(history, "MCU.loss_j") / 1000.0,
                 "battery": final(history, "BMS.loss_j") / 1000.0,
                 "driveline": (final(history, "TCM.input_j") - final(history, "TCM.output_j")) / 1000.0,
                 "friction_brake": final(history, "VDS.brake_j") / 1000.0,
                 "accessory": final(history, "BMS.accessory_j") / 1000.0}
    m = {"net_battery_wh_per_km": internal, "battery_dc_wh_per_km": internal,
         "soc_start": float(soc[0]), "soc_end": float(soc[-1]), "soc_lowest": float(soc.min()),
         "bms_over_limit_wh": final(history, "BMS.over_limit_j") / J_PER_WH}
    return m, losses_kj


def hybrid_metrics(history: Mapping[str, np.ndarray], m: Mapping[str, float], fuel_j: float, shaft_j: float,
                   fuel_losses_kj: Mapping[str, float], fuel: Energy) -> dict:
    """What a car with an engine and a battery adds to its ``wheel_metrics`` ``m`` (docs/models.md §9).

    ``fuel_j``, ``shaft_j``: fuel burnt and engine shaft energy (J); ``fuel_losses_kj``: the losses on
    the fuel side (``engine``, ``generator``), to which the ``electric_side`` losses are added. The
    efficiencies take E_in = fuel + the battery energy drawn (never the grid's); the charge balance is
    the net battery energy over the fuel energy (%); the energy balance error is fuel + net battery −
    Σ losses − net tractive, over fuel + |net battery| (%).
    """
    km = m["distance_km"]
    side, electric_losses = electric_side(history, km)
    losses_kj = {**fuel_losses_kj, **electric_losses}
    internal_j = final(history, "BMS.internal_j")
    net_j = m["net_tractive_wh_per_km"] * km * J_PER_WH
    fuel_wh_per_km = fuel_j / J_PER_WH / km
    net_battery = side["net_battery_wh_per_km"]
    e_in = fuel_wh_per_km + max(net_battery, 0.0)
    burnt = fuel_j > 0.0
    return {
        "fuel_wh_per_km": fuel_wh_per_km,
        "mpgge": mpgge(fuel_wh_per_km) if burnt else None,
        "wtw_ghg_g_per_km": wtw_ghg_g_per_km(fuel_wh_per_km, fuel),
        "range_km": tank_range_km(fuel_wh_per_km, fuel) if burnt else None,
        **side,
        "propel_powertrain_eff_pct": 100.0 * m["positive_wh_per_km"] / e_in if e_in > 0.0 else None,
        "road_load_powertrain_eff_pct": 100.0 * m["net_tractive_wh_per_km"] / e_in if e_in > 0.0 else None,
        "avg_engine_eff_pct": 100.0 * shaft_j / fuel_j if burnt else None,
        "charge_balance_pct": 100.0 * net_battery / fuel_wh_per_km if burnt else None,
        "losses_kj": losses_kj,
        "energy_balance_error_pct": 100.0 * (fuel_j + internal_j - 1000.0 * sum(losses_kj.values()) - net_j)
                                    / (fuel_j + abs(internal_j)),
    }
