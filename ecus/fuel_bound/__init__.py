"""The least charge-sustaining fuel any supervisory strategy could reach with a powertrain on a cycle.

``cs_fuel_bound(params, cycle)``: dynamic programming over the battery's SOC (``dp``) on the choices
the components allow in each interval (``parallel``: through-the-road hybrids; ``series``). It separates what a
powertrain can do from what a rule-based HVSC makes of it, and it bounds from below any charge-
sustaining result of the same components on the same cycle (the bench's forward runs included).
"""

from __future__ import annotations

from ecus.fuel_bound import dp, parallel, series
from ecus.plant import battery as bat
from ecus.plant.glider import interval_power
from ecus.units import J_PER_WH

#: the SOC grid's step as battery energy (Wh): 0.0005 of pttr-hev's 2.8 kWh pack; the bound moves by
#: < 0.3 % between this step and a step twice as coarse (tests/ecus/fuel_bound). A step fixed as a
#: fraction of SOC (0.0005, before) is 3.6 Wh on a 7.1 kWh pack: the policy's replay then ends up to
#: 0.0015 of SOC (11 Wh) above its target and pttr-phev's UDDS bound came out 0.4 % high
SOC_STEP_WH = 1.4


def soc_step_for(params) -> float:
    """The SOC grid's step (fraction) of a car's pack: ``SOC_STEP_WH`` of its energy."""
    return SOC_STEP_WH / bat.energy_wh(params.battery)


def has_bound(params) -> bool:
    """Whether the fuel bound covers a vehicle: series and through-the-road parallel hybrids."""
    if params.architecture == "parallel":
        return params.parallel.coupling == "rear_axle"
    return params.architecture == "series"


def _require_bound(params) -> None:
    if not has_bound(params):
        raise ValueError(f"{params.name}: the fuel bound covers series and through-the-road parallel hybrids "
                         "(parallel.coupling: rear_axle)")


def _cycle_options(params, cycle_name: str, dt, v, force, n_torques: int, **narrower):
    if params.architecture == "series":
        if narrower:
            raise ValueError(f"{params.name}: {', '.join(narrower)} are through-the-road options")
        return series.cycle_options(params, cycle_name, dt, v, force)
    return parallel.cycle_options(params, cycle_name, dt, v, force, n_torques, **narrower)


def cs_fuel_bound(params, cycle, soc_step: float | None = None, n_torques: int = 30,
                  soc_change: float = 0.0, **narrower) -> dict:
    """Least fuel (Wh/km) over ``cycle`` (``time_s``, ``speed_m_per_s``, ``grade``, ``name``) from the
    middle of the battery's window ending at or above it plus ``soc_change`` (``fuel_bound``).

    ``soc_change`` < 0 is the bound of a run that ends that much lower: a forward CS run is charge
    balanced only within 1 % of its fuel energy, and that battery energy is worth about 3 % of fuel
    at the bound's costate, so a forward run is compared with the bound at its own SOC change
    (``BatteryHybrid.table``), not at zero. ``narrower``: ``line_only``, ``any_gear`` of a
    through-the-road car (``parallel.cycle_options``)."""
    _require_bound(params)
    b = params.battery
    mid = 0.5 * (b.soc_min + b.soc_max)
    return fuel_bound(params, cycle, mid, mid + soc_change, soc_step, n_torques, **narrower)


def fuel_bound(params, cycle, soc_start: float, soc_end: float | None = None, soc_step: float | None = None,
               n_torques: int = 30, **narrower) -> dict:
    """Least fuel (Wh/km) over ``cycle`` from ``soc_start`` ending at or above ``soc_end`` (default: the
    start), inside the battery's window; with the engine's shaft energy, its average efficiency, its
    time on, and the intervals the powertrain could not meet."""
    _require_bound(params)
    b = params.battery
    soc_step = soc_step_for(params) if soc_step is None else soc_step
    dt, v, force, _ = interval_power(params.glider, cycle.time_s, cycle.speed_m_per_s, cycle.grade)
    steps, short = _cycle_options(params, cycle.name, dt, v, force, n_torques, **narrower)
    grid = dp.SocGrid(b.soc_min, b.soc_max, 1 + round((b.soc_max - b.soc_min) / soc_step))
    sol = dp.solve(steps, soc_start, grid, soc_end)
    km = float((v * dt).sum()) / 1000.0
    on = sum(float(dt[k]) for k, c in enumerate(sol.choice) if steps[k].fuel_j[c] > 0.0)
    net_wh = float(sol.soc[0] - sol.soc[-1]) * bat.energy_wh(b)
    return {"fuel_wh_per_km": sol.fuel_j / J_PER_WH / km,
            "engine_shaft_wh_per_km": sol.shaft_j / J_PER_WH / km,
            "avg_engine_eff_pct": 100.0 * sol.shaft_j / sol.fuel_j if sol.fuel_j > 0.0 else 0.0,
            "engine_on_pct": 100.0 * on / float(dt.sum()),
            "net_battery_wh_per_km": net_wh / km,
            "soc_start": float(sol.soc[0]), "soc_end": float(sol.soc[-1]),
            "distance_km": km, "intervals_short": short}
