"""Range checks for parameter dataclasses (their ``__post_init__`` calls these)."""

from __future__ import annotations

import math


def check_range(name: str, value: float, lo: float | None = None, hi: float | None = None,
                lo_open: bool = False) -> None:
    """For ``__post_init__``: raise ``ValueError`` naming the field if ``value`` is outside the range."""
    if not math.isfinite(value):
        raise ValueError(f"{name}: expected a finite number, got {value!r}")
    if lo is not None and (value <= lo if lo_open else value < lo):
        raise ValueError(f"{name}: expected a value {'>' if lo_open else '>='} {lo:g}, got {value:g}")
    if hi is not None and value > hi:
        raise ValueError(f"{name}: expected a value <= {hi:g}, got {value:g}")
