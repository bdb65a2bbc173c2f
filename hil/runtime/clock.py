"""Where time comes from. Frames are stamped by the clock; ECUs receive ``t_s``."""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    def now_ns(self) -> int:
        """Current time in integer nanoseconds since the run started."""


class VirtualClock:
    """Integer-nanosecond clock moved only by the lockstep runtime."""

    def __init__(self) -> None:
        self._now_ns = 0

    def now_ns(self) -> int:
        return self._now_ns

    def set_ns(self, t_ns: int) -> None:
        if t_ns < self._now_ns:
            raise ValueError("virtual time cannot go backwards")
        self._now_ns = t_ns


class WallClock:
    """Monotonic wall time since construction (``time.perf_counter_ns``)."""

    #: sleep until this close to a deadline, then spin. 0: sleep only, which measured better with
    #: several ECU processes sharing two cores (spinning steals their CPU)
    SPIN_NS = 0

    def __init__(self) -> None:
        self._t0_ns = time.perf_counter_ns()

    def now_ns(self) -> int:
        return time.perf_counter_ns() - self._t0_ns

    def sleep_until(self, t_ns: int) -> int:
        """Wait for the absolute time ``t_ns``; returns how late it woke (ns, >= 0)."""
        remaining = t_ns - self.now_ns()
        if remaining > self.SPIN_NS:
            time.sleep((remaining - self.SPIN_NS) / 1e9)
        while (now := self.now_ns()) < t_ns:
            pass
        return now - t_ns


def stamp_age_ns(timestamp_s: float) -> int:
    """How long ago (ns) an epoch timestamp was (a frame's kernel receive stamp, ``msg.timestamp``)."""
    return time.time_ns() - round(timestamp_s * 1e9)
