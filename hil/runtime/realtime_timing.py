"""Timing measured in real-time runs: activation jitter, deadline misses, lost frames, bus load."""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from hil.runtime.stall_monitor import Miss, current_cpu


#: the first misses are listed (time, node, lateness) so coinciding stalls can be told from one slow ECU
MISSES_LISTED = 100


def miss_list(misses: list[Miss]) -> list[dict]:
    """The first ``MISSES_LISTED`` misses: time (s after t0), node, lateness (ms), CPU (None: unknown)."""
    return [{"t_s": m.due_ns / 1e9, "node": m.node, "late_ms": m.late_ns / 1e6, "cpu": m.cpu}
            for m in misses[:MISSES_LISTED]]


class TimingRecorder:
    """Send times per message (to get periods and jitter) and lateness per ECU activation."""

    def __init__(self) -> None:
        self._sent: dict[str, list[int]] = defaultdict(list)
        self._nominal_ns: dict[str, int] = {}
        self._late: dict[str, list[int]] = defaultdict(list)
        self._misses: list[Miss] = []

    def sent(self, message: str, period_ns: int, t_ns: int) -> None:
        self._nominal_ns[message] = period_ns
        self._sent[message].append(t_ns)

    def activation(self, node: str, late_ns: int, due_ns: int, allowed_ns: int) -> None:
        """One activation of ``node``, due at ``due_ns`` after t0, that started ``late_ns`` late;
        later than ``allowed_ns`` is a deadline miss (noted with the CPU it runs on)."""
        self._late[node].append(late_ns)
        if late_ns > allowed_ns:
            self._misses.append(Miss(due_ns, node, late_ns, current_cpu()))

    @property
    def misses(self) -> list[Miss]:
        """Every deadline miss so far (ns after t0)."""
        return list(self._misses)

    def bits_sent(self, frame_bits_of) -> int:
        """Wire bits of everything sent, with ``frame_bits_of(message) -> bits`` per frame."""
        return sum(len(stamps) * frame_bits_of(name) for name, stamps in self._sent.items())

    def report(self, frames_lost: int) -> dict:
        """The ``timing`` block: per message count, mean period and jitter percentiles (ms)."""
        messages = {}
        for name, stamps in sorted(self._sent.items()):
            periods = np.diff(np.asarray(stamps, dtype=np.int64)) / 1e6
            nominal = self._nominal_ns[name] / 1e6
            jitter = np.abs(periods - nominal) if len(periods) else np.zeros(1)
            messages[name] = {"count": len(stamps), "mean_period_ms": float(np.mean(periods)) if len(periods) else None,
                              "jitter_p50_ms": float(np.percentile(jitter, 50)),
                              "jitter_p99_ms": float(np.percentile(jitter, 99)),
                              "jitter_max_ms": float(np.max(jitter))}
        late = {node: np.asarray(v) for node, v in self._late.items()}
        return {"messages": messages,
                "activations": sum(len(v) for v in late.values()),
                "deadline_misses": len(self._misses),
                "deadline_miss_list": miss_list(self._misses),
                "activation_late_p99_ms": {n: float(np.percentile(v, 99)) / 1e6 for n, v in late.items()},
                "frames_lost": frames_lost}
