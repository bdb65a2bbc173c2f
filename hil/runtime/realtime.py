"""Real-time runtime: ECUs paced by the wall clock against absolute deadlines, on any python-can bus.

Tick k is due at ``t0 + k·tick``; the runtime sleeps until then (and spins the
last fraction of a millisecond), so sleep overshoot never accumulates. Catch-up
policy: a late activation runs at once and the schedule is not shifted; an
activation that starts more than half its ECU's period late counts as a deadline miss.
ECUs always see their nominal ``t_s`` (k·tick), so the physics is the same as
in lockstep; only the bus and the timing are real.
"""

from __future__ import annotations

import gc
import os
from collections.abc import Callable, Sequence

import can

from hil.bus_timing import frame_bits
from hil.clock import WallClock
from hil.ecu import Connect, Ecu, EcuHost, common_tick_ns
from hil.errors import HilError, StepError
from hil.latency import ReactionMeter
from hil.network import Network
from hil.results import History
from hil.schedule import deadline_ns, to_ns
from hil.timing import TimingRecorder


RECORD_PERIOD_NS = 1_000_000
#: how often a run's ``until()`` is asked (s)
UNTIL_EVERY_S = 0.05


RT_PRIORITY = 10
#: ``bus_load_pct`` is the load these frames would put on a classical CAN bus of this rate
BUS_LOAD_BITRATE_BPS = 500_000


def realtime_priority() -> str:
    """Ask for SCHED_FIFO (as HIL benches run); without the privilege, stay on the normal scheduler."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(RT_PRIORITY))
        return f"SCHED_FIFO {RT_PRIORITY}"
    except (AttributeError, OSError):
        return "SCHED_OTHER"


def normal_priority() -> None:
    """Back to SCHED_OTHER: what follows a run (reports, JSON) must not starve ECUs still running."""
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (AttributeError, OSError):
        pass


def drain(bus: can.BusABC) -> list[can.Message]:
    """Every frame waiting on a bus, without blocking."""
    frames = []
    while (msg := bus.recv(0.0)) is not None:
        frames.append(msg)
    return frames


class RealtimeRun:
    """ECU hosts stepped in real time, each on its own bus endpoint opened by ``connect``."""

    def __init__(self, network: Network, ecus: Sequence[Ecu], connect: Connect, clock: WallClock | None = None,
                 record: bool = False) -> None:
        """``record=True`` opens one more endpoint that takes every frame: for the listeners (logs) and
        to measure the command → reaction latency of the pairs the DBC declares (``hil.latency``)."""
        # the recorder drains every RECORD_PERIOD_NS so socket buffers never overflow
        self.tick_ns = common_tick_ns(network, ecus, [RECORD_PERIOD_NS] if record else [])
        self.clock = clock or WallClock()
        self.network = network
        self.hosts: list[EcuHost] = []
        try:
            for ecu in ecus:
                self.hosts.append(EcuHost(ecu, network, connect, self.tick_ns))
        except can.CanError as exc:
            self.close()
            raise HilError(f"cannot open the bus: {exc}") from None
        except BaseException:
            self.close()
            raise
        self.recorder_bus = connect("RECORDER", None) if record else None
        self.history = History()
        self.timing_recorder = TimingRecorder()
        self.reaction_meter = ReactionMeter(network) if record else None
        self.listeners: list[Callable[[can.Message], None]] = [self.reaction_meter] if record else []
        self.wall_s = 0.0
        self.duration_s = 0.0

    def run(self, duration_s: float, progress: Callable[[float], None] | None = None,
            t0_ns: int | None = None, until: Callable[[], bool] | None = None) -> History:
        """Run ticks 0..N of ``[0, duration_s]``; tick 0 is at ``t0_ns`` on the clock (default: now).
        ``until()``, asked every ``UNTIL_EVERY_S``, ends the run early when it returns True."""
        self.scheduler = realtime_priority()
        gc_was_enabled = gc.isenabled()
        gc.disable()  # a collection in the loop is a deadline miss; collect between runs instead
        self.duration_s = duration_s
        try:
            return self._loop(to_ns(duration_s) // self.tick_ns + 1, t0_ns, progress, until)
        finally:
            normal_priority()
            if gc_was_enabled:
                gc.enable()

    def _loop(self, n_ticks: int, t0_ns: int | None, progress, until=None) -> History:
        clock, tick, recorder = self.clock, self.tick_ns, self.timing_recorder
        snapshotters = [(h.node, h.ecu.snapshot) for h in self.hosts if hasattr(h.ecu, "snapshot")]
        due = [(h, [(name, every, every * tick) for name, every in h.tx_schedule]) for h in self.hosts]
        t0 = clock.now_ns() if t0_ns is None else t0_ns
        report_every = max(1, n_ticks // 200)
        until_every = max(1, to_ns(UNTIL_EVERY_S) // tick)
        for k in range(n_ticks):
            late = clock.sleep_until(deadline_ns(t0, k, tick))
            if late >= tick:  # behind schedule: let the other ECUs at our priority run before catching up
                os.sched_yield()
            t_s = k * tick / 1e9
            for host, schedule in due:
                if k % host.every:
                    continue
                recorder.activation(host.node, late, k * tick, host.every * tick // 2)
                try:
                    host.receive(drain(host.bus))
                    host.step(k, t_s)
                except can.CanError as exc:
                    raise HilError(f"t={t_s:.3f} s, node {host.node}: bus failed: {exc}") from None
                except Exception as exc:
                    raise StepError(t_s, host.node, f"{type(exc).__name__}: {exc}") from exc
                sent_ns = clock.now_ns() - t0
                for name, every, period_ns in schedule:
                    if k % every == 0:
                        recorder.sent(name, period_ns, sent_ns)
            if self.recorder_bus is not None:
                self._record()
            self.history.record(t_s, {node: snap() for node, snap in snapshotters})
            if progress is not None and k % report_every == 0:
                progress(t_s)
            if until is not None and k % until_every == 0 and until():
                self.duration_s = t_s
                break
        self.wall_s = (clock.now_ns() - t0) / 1e9
        if self.recorder_bus is not None:
            self._record()
        return self.history

    def _record(self) -> None:
        try:
            frames = drain(self.recorder_bus)
        except can.CanError as exc:
            raise HilError(f"recorder: bus failed: {exc}") from None
        for listener in self.listeners:
            for msg in frames:
                listener(msg)

    def timing(self) -> dict:
        lost = sum(h.stats.counter_gaps for h in self.hosts)
        report = self.timing_recorder.report(lost)
        bits = self.timing_recorder.bits_sent(
            lambda name: frame_bits(self.network.message(name).length, self.network.message(name).is_extended_id))
        if self.reaction_meter is not None:
            report["reaction_latency"] = self.reaction_meter.report()
        if self.wall_s:
            report["bus_load_pct"] = round(100.0 * bits / (BUS_LOAD_BITRATE_BPS * self.wall_s), 2)
        report.update({"scheduler": getattr(self, "scheduler", None), "frames_rejected": sum(h.stats.rejected for h in self.hosts),
                       "frames_received": sum(h.stats.accepted for h in self.hosts),
                       "tick_ms": self.tick_ns / 1e6, "wall_s": round(self.wall_s, 3),
                       "realtime_factor": round(self.duration_s / self.wall_s, 3) if self.wall_s else None})
        return report

    def close(self) -> None:
        for h in self.hosts:
            h.bus.shutdown()
        if getattr(self, "recorder_bus", None) is not None:
            self.recorder_bus.shutdown()

    def __enter__(self) -> RealtimeRun:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
