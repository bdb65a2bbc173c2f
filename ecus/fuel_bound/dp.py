"""Deterministic dynamic programming over the battery's SOC (Bellman's backward recursion).

A cycle is a sequence of intervals; in each, the powertrain can meet the wheel demand in a finite
set of ways (``Options``: engine on at one of several torques, or off), each with its fuel energy
(J) and its SOC change. ``solve`` finds the sequence of choices of least total fuel that ends at or
above a given SOC (the start: charge sustaining) without leaving the SOC window: the lowest fuel any
supervisory strategy could reach with these components on this cycle.

The value function lives on a uniform SOC grid and is interpolated linearly between points, the
usual discretisation (Sundström & Guzzella's ``dpm``); the policy found is then replayed forward
from the starting SOC, and that replay (not the grid's value) is the result, so the reported fuel is
one a strategy actually achieves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: fuel (J) charged per unit of SOC short of the start at the end: large enough that no solution
#: trades SOC for fuel, finite so that interpolation near the constraint stays defined
SHORTFALL_PENALTY_J = 1e13


@dataclass(frozen=True)
class Options:
    """The choices of one interval: arrays of equal length (at least one choice)."""

    fuel_j: np.ndarray        # fuel energy of the interval (J)
    dsoc: np.ndarray          # SOC change over the interval (fraction)
    shaft_j: np.ndarray       # engine shaft energy of the interval (J), for the report

    def __post_init__(self) -> None:
        if not (len(self.fuel_j) == len(self.dsoc) == len(self.shaft_j) >= 1):
            raise ValueError("options: fuel_j, dsoc and shaft_j need the same length, at least 1")


@dataclass(frozen=True)
class SocGrid:
    """Where the value function is kept: ``points`` SOC values from ``lo`` to ``hi``."""

    lo: float
    hi: float
    points: int = 1201

    def __post_init__(self) -> None:
        if not (0.0 <= self.lo < self.hi <= 1.0) or self.points < 3:
            raise ValueError(f"SOC grid: expected 0 <= lo < hi <= 1 and >= 3 points, got "
                             f"{self.lo}, {self.hi}, {self.points}")

    def values(self) -> np.ndarray:
        return np.linspace(self.lo, self.hi, self.points)


@dataclass(frozen=True)
class Solution:
    """The optimal sequence replayed from the start: the choice per interval and its totals."""

    choice: np.ndarray        # index into each interval's options
    fuel_j: float
    shaft_j: float
    soc: np.ndarray           # SOC at the start of each interval and at the end (len + 1)


def solve(steps: Sequence[Options], soc_start: float, grid: SocGrid, soc_end: float | None = None) -> Solution:
    """Least-fuel choices over ``steps`` from ``soc_start``, ending at or above ``soc_end`` (default:
    the start, charge sustaining), inside ``grid``."""
    soc_end = soc_start if soc_end is None else soc_end
    for name, x in (("soc_start", soc_start), ("soc_end", soc_end)):
        if not grid.lo <= x <= grid.hi:
            raise ValueError(f"{name} {x} outside the SOC grid [{grid.lo}, {grid.hi}]")
    soc = grid.values()
    value = np.where(soc >= soc_end, 0.0, SHORTFALL_PENALTY_J * (soc_end - soc))
    values = [value]  # cost to go after each interval, last first
    for o in reversed(steps):
        value = _costs(o, soc, soc, value).min(axis=0)
        values.append(value)
    values.reverse()
    step = (grid.hi - grid.lo) / (grid.points - 1)
    if not np.interp(soc_start, soc, values[0]) < 0.5 * SHORTFALL_PENALTY_J * step:  # inf, or a shortfall
        raise ValueError(f"no sequence of choices from SOC {soc_start} stays inside [{grid.lo}, {grid.hi}] "
                         f"and ends at or above {soc_end}")
    return _replay(steps, values[1:], soc_start, grid)


def _costs(o: Options, soc: np.ndarray, grid_soc: np.ndarray, value_after: np.ndarray) -> np.ndarray:
    """Fuel now plus the cost to go, per choice (rows) and starting SOC (columns, an array); inf where
    the SOC would leave the grid."""
    nxt = soc[None, :] + o.dsoc[:, None]
    cost = o.fuel_j[:, None] + np.interp(nxt, grid_soc, value_after)
    cost[(nxt < grid_soc[0]) | (nxt > grid_soc[-1])] = np.inf
    return cost


def _replay(steps: Sequence[Options], values_after: Sequence[np.ndarray], soc_start: float,
            grid: SocGrid) -> Solution:
    """Follow the optimal choices from ``soc_start``: in each interval the choice of least fuel plus
    cost to go at the SOC reached (interpolated), so the replay keeps to the constraint."""
    grid_soc = grid.values()
    choice = np.empty(len(steps), dtype=int)
    soc = np.empty(len(steps) + 1)
    soc[0] = soc_start
    fuel = shaft = 0.0
    for k, o in enumerate(steps):
        c = choice[k] = int(np.argmin(_costs(o, soc[k:k + 1], grid_soc, values_after[k])[:, 0]))
        fuel += float(o.fuel_j[c])
        shaft += float(o.shaft_j[c])
        soc[k + 1] = soc[k] + float(o.dsoc[c])
    return Solution(choice, fuel, shaft, soc)
