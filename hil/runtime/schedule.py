"""Drift-free periodic schedules, shared by both runtimes.

Deadlines are ``t0_ns + k * period_ns`` computed from integers, never by
accumulating sleeps, so an overrun delays one activation and not the rest.
"""

from __future__ import annotations

import math


def to_ns(t_s: float) -> int:
    """Seconds to integer nanoseconds (rounded, so 0.01 s is exactly 10_000_000)."""
    return round(t_s * 1e9)


def deadline_ns(t0_ns: int, k: int, period_ns: int) -> int:
    """The k-th deadline of a schedule starting at ``t0_ns``."""
    return t0_ns + k * period_ns


def tick_ns(periods_ns: list[int]) -> int:
    """The lockstep tick: the greatest common divisor of all periods."""
    if not periods_ns or min(periods_ns) <= 0:
        raise ValueError("periods must be positive")
    return math.gcd(*periods_ns)


def every_ticks(period_ns: int, tick: int) -> int:
    """How many ticks one period spans (the period must be a multiple of the tick)."""
    if period_ns % tick:
        raise ValueError(f"period {period_ns} ns is not a multiple of the tick {tick} ns")
    return period_ns // tick
