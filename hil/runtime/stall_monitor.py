"""Machine stalls measured beside a real-time run, and the run's deadline misses told apart by them.

One do-nothing canary process per CPU, pinned to it and above the ECUs' priority
(SCHED_FIFO ``CANARY_PRIORITY`` against their ``RT_PRIORITY``), wakes every
``PERIOD_NS`` (less often where a wake-up costs more than ``MAX_CPU_SHARE`` of it). A wake-up more than ``THRESHOLD_NS`` late can only be the CPU
itself taken away (the hypervisor, the kernel), never an ECU: it is a stall
episode. A deadline miss is *explained* when a stall of the CPU it ran on (any
CPU when that is unknown) overlaps it, else *unexplained*. The steal time is
``/proc/stat``'s steal column over the run. Where the OS refuses pinning or
SCHED_FIFO the canaries run anyway, and the timing block says so.

The pure pieces (:func:`detect_stalls`, :func:`classify`, :func:`parse_steal`)
work on integers in ns; the canary is ``python -m hil.runtime.stall_monitor CPU``.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import select
import subprocess
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

#: the canary wakes this often (ns)
PERIOD_NS = 1_000_000
#: a wake-up later than this is a stall (ns)
THRESHOLD_NS = 2_000_000
#: above the ECUs' SCHED_FIFO 10 (``hil.runtime.realtime.RT_PRIORITY``)
CANARY_PRIORITY = 50
#: a stall this close (ns) before or after a miss still explains it (the canary sees a stall's start
#: only to within its period, and a woken ECU needs a moment to run)
SLACK_NS = PERIOD_NS
#: a canary takes at most this share of its CPU: where a wake-up costs more (QEMU's software
#: emulation: about 0.3 ms of CPU, a third of a vCPU at 1 ms), it wakes less often (whole ms)
MAX_CPU_SHARE = 0.05
#: wake-ups a canary times before READY to know its cost
CALIBRATION_WAKEUPS = 50
#: explained miss episodes listed in the timing block
EPISODES_LISTED = 20
STEAL_COLUMN = 8  # cpuN user nice system idle iowait irq softirq steal ...
READY = "READY"


@dataclass(frozen=True)
class Stall:
    """The CPU ``cpu`` (None: unknown, the canary was not pinned) taken away from ``start_ns`` to ``end_ns``."""

    cpu: int | None
    start_ns: int
    end_ns: int

    @property
    def ms(self) -> float:
        return (self.end_ns - self.start_ns) / 1e6


@dataclass(frozen=True)
class Miss:
    """An activation of ``node`` due at ``due_ns`` that started ``late_ns`` late, on ``cpu`` (None: unknown)."""

    due_ns: int
    node: str
    late_ns: int
    cpu: int | None = None


def detect_stalls(wakeups_ns: Iterable[int], period_ns: int = PERIOD_NS, threshold_ns: int = THRESHOLD_NS,
                  cpu: int | None = None) -> list[Stall]:
    """Stalls in a canary's wake-up times (ns, ascending): a gap longer than ``period_ns + threshold_ns``
    is a stall from where the next wake-up was due (previous + period) to the late one; stalls that
    touch (less than a period apart) merge into one."""
    stalls: list[Stall] = []
    previous = None
    for t in wakeups_ns:
        if previous is not None and t - previous > period_ns + threshold_ns:
            start = previous + period_ns
            if stalls and start - stalls[-1].end_ns <= period_ns:
                stalls[-1] = Stall(cpu, stalls[-1].start_ns, t)
            else:
                stalls.append(Stall(cpu, start, t))
        previous = t
    return stalls


def overlaps(miss: Miss, stall: Stall, slack_ns: int = SLACK_NS) -> bool:
    """The stall (on the miss's CPU, or either CPU unknown) overlaps ``[due, due + late]`` within ``slack_ns``."""
    same_cpu = miss.cpu is None or stall.cpu is None or miss.cpu == stall.cpu
    return same_cpu and stall.start_ns <= miss.due_ns + miss.late_ns + slack_ns \
        and stall.end_ns >= miss.due_ns - slack_ns


def classify(misses: Sequence[Miss], stalls: Sequence[Stall],
             slack_ns: int = SLACK_NS) -> tuple[list[tuple[Miss, Stall]], list[Miss]]:
    """``(explained, unexplained)``: each miss with the longest stall overlapping it, or alone."""
    explained, unexplained = [], []
    for miss in misses:
        found = [s for s in stalls if overlaps(miss, s, slack_ns)]
        if found:
            explained.append((miss, max(found, key=lambda s: s.end_ns - s.start_ns)))
        else:
            unexplained.append(miss)
    return explained, unexplained


def calibrated_period_ns(cost_ns: float, period_ns: int = PERIOD_NS, share: float = MAX_CPU_SHARE) -> int:
    """The canary's period: ``period_ns``, or the whole ms in which one wake-up costing ``cost_ns``
    of CPU takes no more than ``share`` of it."""
    needed = math.ceil(cost_ns / share)
    return period_ns if needed <= period_ns else -(-needed // 1_000_000) * 1_000_000


def parse_steal(text: str) -> dict[str, int]:
    """``{"cpu": total, "cpu0": ..., ...}``: the steal column of a ``/proc/stat`` text (clock ticks)."""
    steal = {}
    for line in text.splitlines():
        fields = line.split()
        if fields and fields[0].startswith("cpu") and len(fields) > STEAL_COLUMN:
            steal[fields[0]] = int(fields[STEAL_COLUMN])
    return steal


def steal_ms(before: dict[str, int], after: dict[str, int], ticks_per_s: int) -> dict[str, float]:
    """Steal time (ms) per ``/proc/stat`` row between two :func:`parse_steal` readings."""
    return {cpu: round((after[cpu] - before.get(cpu, after[cpu])) * 1000 / ticks_per_s, 1) for cpu in after}


def read_steal() -> dict[str, int] | None:
    try:
        with open("/proc/stat") as f:
            return parse_steal(f.read())
    except OSError:
        return None


def episodes(explained: Sequence[tuple[Miss, Stall]], t0_ns: int = 0) -> list[dict]:
    """Explained misses grouped by their stall: per stall its CPU, start (s, run time) and length
    (ms), and the misses' count, nodes and worst lateness (ms)."""
    by_stall: dict[Stall, list[Miss]] = {}
    for miss, stall in explained:
        by_stall.setdefault(stall, []).append(miss)
    return [{"stall": {"cpu": s.cpu, "t_s": round((s.start_ns - t0_ns) / 1e9, 4), "ms": round(s.ms, 2)},
             "misses": len(ms), "nodes": sorted({m.node for m in ms}),
             "late_max_ms": round(max(m.late_ns for m in ms) / 1e6, 2)}
            for s, ms in sorted(by_stall.items(), key=lambda item: item[0].start_ns)]


def stall_summary(stalls: Sequence[Stall]) -> dict:
    """``count``, ``longest_ms``, ``total_ms`` of the stalls."""
    lengths = [s.ms for s in stalls]
    return {"count": len(lengths), "longest_ms": round(max(lengths, default=0.0), 2),
            "total_ms": round(sum(lengths, 0.0), 2)}


_libc = None


def current_cpu() -> int | None:
    """The CPU this thread runs on now (``sched_getcpu``), or None where unknown."""
    global _libc
    try:
        if _libc is None:
            _libc = ctypes.CDLL(None, use_errno=True)
        cpu = _libc.sched_getcpu()
    except (OSError, AttributeError):
        return None
    return cpu if cpu >= 0 else None


def timing_keys(misses: Sequence[Miss], stalls: Sequence[Stall] | None, monitor: str,
                steal: dict[str, float] | None, t0_ns: int = 0) -> dict:
    """The timing block's stall keys; ``stalls`` None: no monitor, every miss unexplained."""
    explained, unexplained = classify(misses, stalls or []) if stalls is not None else ([], list(misses))
    return {"deadline_misses": len(misses), "deadline_misses_unexplained": len(unexplained),
            "deadline_misses_explained": episodes(explained, t0_ns)[:EPISODES_LISTED],
            "stalls": stall_summary(stalls or []), "steal_ms": None if steal is None else steal.get("cpu"),
            "steal_ms_per_cpu": None if steal is None else {k: v for k, v in steal.items() if k != "cpu"},
            "stall_monitor": monitor}


class StallMonitor:
    """Canary processes, one per CPU this process may use, from :meth:`start` to :meth:`stop`.

    Stalls are stamped on ``time.perf_counter_ns`` (CLOCK_MONOTONIC, shared by every process)."""

    def __init__(self, period_ns: int = PERIOD_NS, threshold_ns: int = THRESHOLD_NS) -> None:
        self.period_ns, self.threshold_ns = period_ns, threshold_ns
        self.procs: list[subprocess.Popen] = []
        self.stalls: list[Stall] | None = None
        self.settings: set[str] = set()
        self._steal_before: dict[str, int] | None = None
        self.steal: dict[str, float] | None = None
        self.count = 0

    def start(self) -> None:
        """Start the canaries and wait until each watches."""
        cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else [None]
        for cpu in cpus:
            cmd = [sys.executable, "-m", "hil.runtime.stall_monitor", str(-1 if cpu is None else cpu),
                   str(self.period_ns), str(self.threshold_ns)]
            # a session of its own: a Ctrl-C (SIGINT to the terminal's process group) is the run's to handle,
            # which stops the canaries by closing their stdin; they printed KeyboardInterrupt tracebacks
            self.procs.append(subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                               start_new_session=True))
        self.count = len(self.procs)
        for proc in self.procs:
            line = proc.stdout.readline().split()
            if not line or line[0] != READY:
                self.stop()
                raise RuntimeError("a stall-monitor canary did not start")
            self.settings.update(w for w in line[1:] if not w.startswith("period_ns="))
            self.period_ns = max([self.period_ns] + [int(w[10:]) for w in line[1:] if w.startswith("period_ns=")])
        self._steal_before = read_steal()

    def stop(self) -> None:
        """Stop the canaries (idempotent) and collect their stalls and the steal time."""
        if not self.procs:
            return
        after = read_steal()
        if self._steal_before is not None and after is not None:
            self.steal = steal_ms(self._steal_before, after, os.sysconf("SC_CLK_TCK"))
        stalls = []
        for proc in self.procs:
            try:
                out, _ = proc.communicate(input="", timeout=10)
                stalls += [Stall(*row) for row in json.loads(out or "[]")]
            except (subprocess.TimeoutExpired, ValueError):
                proc.kill()
                proc.wait()
        self.procs = []
        self.stalls = sorted(stalls, key=lambda s: s.start_ns)

    def describe(self) -> str:
        """What the OS allowed: e.g. ``2 canaries (1 ms, > 2 ms late is a stall), pinned, SCHED_FIFO 50``."""
        pinned = "pinned" if "pinned" in self.settings else "not pinned (affinity refused: a stall's CPU is unknown)"
        sched = f"SCHED_FIFO {CANARY_PRIORITY}" if "fifo" in self.settings else \
            "SCHED_OTHER (SCHED_FIFO refused: stalls include other processes' CPU use)"
        return f"{self.count} canaries ({self.period_ns / 1e6:g} ms, > {self.threshold_ns / 1e6:g} ms late " \
               f"is a stall), {pinned}, {sched}"

    def __enter__(self) -> StallMonitor:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def canary(cpu: int, period_ns: int, threshold_ns: int) -> list[Stall]:
    """The canary's body: pin, raise priority, time its own wake-ups (:func:`calibrated_period_ns`),
    say READY with the period it keeps, wake every period until stdin closes."""
    settings = []
    try:
        if cpu >= 0:
            os.sched_setaffinity(0, {cpu})
            settings.append("pinned")
    except (AttributeError, OSError):
        pass
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(CANARY_PRIORITY))
        settings.append("fifo")
    except (AttributeError, OSError):
        try:
            os.nice(-10)
        except OSError:
            pass
    cpu_before = time.process_time_ns()
    wakeups = _wake(period_ns, CALIBRATION_WAKEUPS)
    period_ns = calibrated_period_ns((time.process_time_ns() - cpu_before) / max(1, len(wakeups)), period_ns)
    print(READY, *settings, f"period_ns={period_ns}", flush=True)
    wakeups = _wake(period_ns)
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (AttributeError, OSError):
        pass
    return detect_stalls(wakeups, period_ns, threshold_ns, cpu if "pinned" in settings else None)


def _wake(period_ns: int, limit: int | None = None) -> list[int]:
    """Wake-up times (ns) every ``period_ns`` until stdin closes (or ``limit`` wake-ups)."""
    wakeups: list[int] = []
    now = time.perf_counter_ns
    due = now()
    stdin = sys.stdin.fileno()
    while limit is None or len(wakeups) < limit:
        due += period_ns
        t = now()
        if t > due:  # late: the next due time on the grid
            due += (t - due) // period_ns * period_ns + period_ns
        if select.select([stdin], [], [], (due - t) / 1e9)[0]:
            break
        wakeups.append(now())
    return wakeups


if __name__ == "__main__":
    cpu_, period_, threshold_ = map(int, sys.argv[1:4])
    try:
        found = canary(cpu_, period_, threshold_)
        print(json.dumps([[s.cpu, s.start_ns, s.end_ns] for s in found]), flush=True)
    except BrokenPipeError:  # the run is gone (killed, or interrupted as the canaries started): quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # the exit's flush too
        sys.exit(1)
