"""Results procedures of hybrids with a battery (docs/models.md §9): charge-balanced CS runs, CD runs, the
SAE J2841 utility factor.

The procedures drive the bench through a callable ``run(soc_start) -> result`` (a result has
``metrics`` and ``history``, as the bench's ``RunResult``), so they know nothing of the bench.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ecus.units import J_PER_WH, M_PER_MILE

#: SAE J2841 fleet utility factor (docs/models.md §9)
UF_NORM_MI = 399.9
UF_COEFFS = (10.52, -7.282, -26.37, 79.08, -77.36, 26.07)
CHARGE_BALANCE_TOLERANCE = 0.01   # |net battery energy| < 1 % of the fuel energy
MAX_ITERATIONS = 10


def utility_factor(cd_range_km: float) -> float:
    """Fleet UF of a charge-depleting range: 1 − exp(−Σ C_i·(x/D_n)^i), x in miles."""
    x = cd_range_km * 1000.0 / M_PER_MILE / UF_NORM_MI
    return 1.0 - math.exp(-sum(c * x ** (i + 1) for i, c in enumerate(UF_COEFFS)))


def imbalance(metrics: Mapping[str, Any]) -> float:
    """Net battery energy (+ = discharged) over the fuel energy of a run (inf if no fuel was burnt)."""
    fuel_wh_per_km = metrics["fuel_wh_per_km"]
    return metrics["net_battery_wh_per_km"] / fuel_wh_per_km if fuel_wh_per_km > 0.0 else math.inf


Run = Callable[[float], Any]


def remembered(run: Run) -> Run:
    """``run`` making each start SOC's run once: asked for a start again, it returns the earlier result.
    A run is a function of its start, so a search that comes back to a start (a bracket's end, a scan
    point as the first guess) gets the same run without running it again; its count is unchanged."""
    done: dict[float, Any] = {}

    def once(soc_start: float) -> Any:
        if soc_start not in done:
            done[soc_start] = run(soc_start)
        return done[soc_start]
    return once


def charge_balanced(run: Run, soc_lo: float, soc_hi: float, soc_guess: float,
                    tolerance: float = CHARGE_BALANCE_TOLERANCE) -> tuple[Any, int]:
    """Iterate the starting SOC until |net battery energy| < ``tolerance`` × fuel energy.

    The SOC gained over a run, h(s) = SOC_end − SOC_start, falls as the start rises (a later
    genset start, more discharge), so the root is bracketed in [``soc_lo``, ``soc_hi``]: each
    run narrows the bracket; the next start is the run's end SOC (the repeated-run fixed point)
    while only one side is known, then the secant of the bracket (bisection if that stalls).
    Returns the first run within tolerance, or the best run after ``MAX_ITERATIONS``, and the
    number of runs asked for (a start asked again is not run again: ``remembered``).
    """
    run = remembered(run)
    lo, hi = (soc_lo, None), (soc_hi, None)   # (start, h) at the bracket's ends
    best, s = None, soc_guess
    for i in range(1, MAX_ITERATIONS + 1):
        result = run(s)
        m = result.metrics
        if best is None or abs(imbalance(m)) < abs(imbalance(best.metrics)):
            best = result
        if abs(imbalance(m)) < tolerance:
            return result, i
        h = m["soc_end"] - m["soc_start"]
        if h > 0.0:
            lo = (s, h)
        else:
            hi = (s, h)
        if lo[1] is not None and hi[1] is not None:
            secant = lo[0] + lo[1] * (hi[0] - lo[0]) / (lo[1] - hi[1])
            width = hi[0] - lo[0]
            s = secant if lo[0] + 0.1 * width < secant < hi[0] - 0.1 * width else 0.5 * (lo[0] + hi[0])
        else:
            s = min(max(m["soc_end"], lo[0]), hi[0])
    return best, MAX_ITERATIONS


@dataclass
class DepletingRuns:
    """A charge-depleting sequence: the cycle repeated from the top of the SOC window until the
    CS floor. ``repeats`` are the runs; the CD figures (distance driven electrically) end where the
    SOC first reaches the floor or the genset first starts (at the floor, a thermostatic genset
    starts on the BMS's rounded SOC report, and its charge may keep the SOC just above it), or,
    for a blended strategy that holds the SOC above the floor, before the first repeat that is
    charge sustaining (SAE J1711's end of the CD test; that repeat is not in the CD figures).
    ``end``: "floor", "charge sustaining", or "" (``max_repeats`` reached first)."""

    repeats: list = field(default_factory=list)
    cd_range_km: float = 0.0
    battery_dc_wh: float = 0.0      # internal battery energy drawn over the CD range
    fuel_wh: float = 0.0            # fuel burnt over the CD range (0 for a thermostatic genset)
    end: str = ""

    @property
    def reached_floor(self) -> bool:
        return self.end == "floor"

    def metrics(self, charger_eff: float, grid_ghg_g_per_kwh: float, fuel_ghg_g_per_kwh: float) -> dict:
        km = self.cd_range_km
        dc = self.battery_dc_wh / km
        fuel = self.fuel_wh / km
        return {"cd_range_km": km, "battery_dc_wh_per_km": dc, "grid_ac_wh_per_km": dc / charger_eff,
                "fuel_wh_per_km": fuel,
                "wtw_ghg_g_per_km": (dc / charger_eff * grid_ghg_g_per_kwh + fuel * fuel_ghg_g_per_kwh) / 1000.0,
                "repeats": len(self.repeats), "reached_floor": self.reached_floor, "cd_end": self.end or None,
                "energy_balance_error_pct": max((r.metrics["energy_balance_error_pct"] for r in self.repeats),
                                                key=abs)}


def _depletion_end(history: Mapping[str, Sequence[float]], soc_floor: float, on_column: str | None) -> int | None:
    """First sample where the genset runs (``on_column``; None: the SOC alone decides) or the SOC is at
    or below the floor (None: neither)."""
    on = history[on_column] if on_column is not None else [0.0] * len(history["BMS.soc"])
    for i, (soc, running) in enumerate(zip(history["BMS.soc"], on)):
        if running or soc <= soc_floor:
            return i
    return None


def charge_depleting(run: Run, soc_top: float, soc_floor: float, max_repeats: int = 30,
                     extra_repeats: int = 0, on_column: str | None = "GCU.on",
                     fuel_column: str = "GCU.fuel_j") -> DepletingRuns:
    """Repeat the cycle (each repeat starting at the previous one's end SOC) until the SOC reaches
    ``soc_floor`` (or the engine named by ``on_column`` first runs), or a repeat that does neither is
    charge sustaining (|net battery| < 1 % of its fuel: a blended strategy holding the SOC above
    the floor; SAE J1711); then ``extra_repeats`` more charge-sustaining repeats in all (for the J1711
    plot). ``fuel_column``: the fuel energy accumulator (J). A parallel hybrid's engine may help
    during CD (blended): ``on_column`` None, its fuel is counted."""
    out = DepletingRuns()
    soc, km, dc_j, fuel_j, extra = soc_top, 0.0, 0.0, 0.0, 0
    while len(out.repeats) < max_repeats:
        r = run(soc)
        out.repeats.append(r)
        h = r.history
        if not out.end:
            i = _depletion_end(h, soc_floor, on_column)
            if i is None and abs(imbalance(r.metrics)) < CHARGE_BALANCE_TOLERANCE:
                out.end, extra = "charge sustaining", extra_repeats - 1  # this repeat is the first CS one
            else:
                k = -1 if i is None else i
                km += h["VDS.distance_m"][k] / 1000.0
                dc_j += h["BMS.internal_j"][k]
                fuel_j += h[fuel_column][k]
                if i is not None:
                    out.end, extra = "floor", extra_repeats
        if out.end:
            if extra <= 0:
                break
            extra -= 1
        soc = r.metrics["soc_end"]
    out.cd_range_km, out.battery_dc_wh, out.fuel_wh = km, dc_j / J_PER_WH, fuel_j / J_PER_WH
    return out
