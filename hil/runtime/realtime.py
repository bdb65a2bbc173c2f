"""Real-time transport: ECUs paced by the wall clock against absolute deadlines, on any python-can bus.

Tick k is due at ``t0 + k·tick``, and an ECU with a phase (:mod:`hil.phases`)
at ``t0 + k·tick + offset``; the runtime sleeps until then (and spins the
last fraction of a millisecond), so sleep overshoot never accumulates. Every
process computes the phases from the same DBC, so ECUs in separate processes
wake in the designed order. Catch-up
policy: a late activation runs at once and the schedule is not shifted; an
activation that starts more than half its ECU's period late counts as a deadline miss.
ECUs always see their nominal ``t_s`` (k·tick + offset), so the physics is the same as
in lockstep; only the bus and the timing are real. With ``stall_monitor=True``
canaries beside the run (``stall_monitor.py``) tell the misses a machine stall
explains from the others.
"""

from __future__ import annotations

import gc
import os
import time
from collections.abc import Iterable, Sequence

import can

from hil.buses.wire_timing import frame_bits
from hil.runtime.clock import WallClock
from hil.ecu import Connect, Ecu, EcuHost, common_tick_ns
from hil.errors import HilError
from hil.network import Network
from hil.own_frames import SentLog, listen_for_bench
from hil.runtime.loop import Activate, FrameListener, Run
from hil.runtime.schedule import deadline_ns
from hil.runtime.realtime_timing import TimingRecorder
from hil.runtime.stall_monitor import Stall, StallMonitor, timing_keys

#: the timing block's ``stall_monitor`` without a monitor
MONITOR_OFF = "off (--no-stall-monitor): every deadline miss counts as unexplained"

#: the recorder endpoint is drained this often, so socket buffers never overflow
RECORD_PERIOD_NS = 1_000_000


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


class RealtimeTransport:
    """ECU hosts stepped in real time, each on its own bus endpoint opened by ``connect``."""

    bus_errors: tuple[type[BaseException], ...] = (can.CanError,)

    def __init__(self, network: Network, ecus: Sequence[Ecu], connect: Connect, clock: WallClock | None = None,
                 record: bool = False, stall_monitor: bool = False, sent: SentLog | None = None) -> None:
        """``record=True`` opens one more endpoint that takes every frame, for the frame listeners;
        ``stall_monitor=True`` starts the canaries (:mod:`hil.runtime.stall_monitor`) now, before tick 0;
        ``sent``: the log ``connect``'s buses keep of what they send, so each host tells its own
        messages' frames from another sender's (:mod:`hil.own_frames`)."""
        self.monitor: StallMonitor | None = None
        self._monitor_off = MONITOR_OFF
        self.tick_ns = common_tick_ns(network, ecus, [RECORD_PERIOD_NS] if record else [])
        self.clock = self.wall_clock = clock or WallClock()
        self.network = network
        self.hosts: list[EcuHost] = []
        self.recorder_bus: can.BusABC | None = None
        try:
            for ecu in ecus:
                self.hosts.append(EcuHost(ecu, network, connect, self.tick_ns, sent))
        except can.CanError as exc:
            self.close()
            raise HilError(f"cannot open the bus: {exc}") from None
        except BaseException:
            self.close()
            raise
        self.nodes = self.hosts
        self.recorder_bus = connect("RECORDER", None) if record else None
        if stall_monitor:
            self.monitor = StallMonitor()
            try:
                self.monitor.start()
            except (OSError, RuntimeError) as exc:  # no canaries here: the run goes on, and says so
                self.monitor.stop()
                self.monitor = None
                self._monitor_off = f"unavailable ({exc}): every deadline miss counts as unexplained"
            except BaseException:
                self.close()
                raise
        self.end_tick = self._record if record else None
        self.timing_recorder = TimingRecorder()
        self.listeners: list[FrameListener] = []
        self.scheduler: str | None = None
        self._gc_was_enabled = False
        self.t0_ns = 0
        self._origin_ns = 0
        self.late_ns = 0

    def add_listener(self, listener: FrameListener) -> None:
        """Every frame the recorder endpoint takes (``record=True``), drained every ``RECORD_PERIOD_NS``."""
        if self.recorder_bus is None:
            raise HilError("this real-time run records no frames (record=False)")
        self.listeners.append(listener)

    def start(self, t0_ns: int) -> None:
        self.t0_ns = t0_ns
        self._origin_ns = time.perf_counter_ns() - self.clock.now_ns()  # the clock's zero on perf_counter
        self.scheduler = realtime_priority()
        self._gc_was_enabled = gc.isenabled()
        gc.disable()  # a collection in the loop is a deadline miss; collect between runs instead

    def stop(self) -> None:
        normal_priority()
        if self.monitor is not None:
            self.monitor.stop()  # after the last tick: the canaries watched all of it
        if self._gc_was_enabled:
            gc.enable()

    def stalls(self) -> list[Stall] | None:
        """The monitor's stalls in run time (ns after tick 0), or None without a monitor."""
        if self.monitor is None or self.monitor.stalls is None:
            return None
        shift = self._origin_ns + self.t0_ns
        return [Stall(s.cpu, s.start_ns - shift, s.end_ns - shift) for s in self.monitor.stalls]

    def monitor_description(self) -> str:
        """The timing block's ``stall_monitor``: what the OS allowed the canaries, or why there are none."""
        return self._monitor_off if self.monitor is None else self.monitor.describe()

    def begin_tick(self, k: int) -> None:
        """Sleep until tick k is due."""
        tick = self.tick_ns
        self.late_ns = late = self.clock.sleep_until(deadline_ns(self.t0_ns, k, tick))
        if late >= tick:  # behind schedule: let the other ECUs at our priority run before catching up
            os.sched_yield()

    def begin_phase(self, t_ns: int) -> None:
        """Sleep until run time ``t_ns`` (a group's offset into its tick)."""
        self.late_ns = self.clock.sleep_until(self.t0_ns + t_ns)

    def activation(self, host: EcuHost) -> Activate:
        tick, clock, recorder = self.tick_ns, self.clock, self.timing_recorder
        schedule = [(slot, slot.every * tick) for slot in host.tx.slots]
        node, offset_ns, allowed_ns, sends = host.node, host.offset_ns, host.every * tick // 2, host.tx.sends

        def activate(k: int, t_s: float) -> None:
            recorder.activation(node, self.late_ns, k * tick + offset_ns, allowed_ns)
            host.receive(drain(host.bus))
            host.step(k, t_s)
            sent_ns = clock.now_ns() - self.t0_ns
            for slot, period_ns in schedule:
                if sends(slot, k):
                    recorder.sent(slot.name, period_ns, sent_ns)
        return activate

    def finish(self, n_ticks: int) -> None:
        if self.recorder_bus is not None:
            self._record()

    def _record(self) -> None:
        try:
            frames = drain(self.recorder_bus)
        except can.CanError as exc:
            raise HilError(f"recorder: bus failed: {exc}") from None
        for listener in self.listeners:
            for msg in frames:
                listener(msg)

    def timing(self, duration_s: float, wall_s: float, reports: dict) -> dict:
        lost = sum(h.stats.counter_gaps for h in self.hosts)
        report = self.timing_recorder.report(lost) | reports
        report.update(timing_keys(self.timing_recorder.misses, self.stalls(), self.monitor_description(),
                                  None if self.monitor is None else self.monitor.steal))
        bits = self.timing_recorder.bits_sent(
            lambda name: frame_bits(self.network.message(name).length, self.network.message(name).is_extended_id))
        if wall_s:
            report["bus_load_pct"] = round(100.0 * bits / (BUS_LOAD_BITRATE_BPS * wall_s), 2)
        report.update({"scheduler": self.scheduler, "frames_rejected": sum(h.stats.rejected for h in self.hosts),
                       "frames_received": sum(h.stats.accepted for h in self.hosts),
                       "tick_ms": self.tick_ns / 1e6, "wall_s": round(wall_s, 3),
                       "realtime_factor": round(duration_s / wall_s, 3) if wall_s else None})
        return report

    def close(self) -> None:
        if self.monitor is not None:
            self.monitor.stop()
        for h in self.hosts:
            h.bus.shutdown()
        if self.recorder_bus is not None:
            self.recorder_bus.shutdown()


class RealtimeRun(Run):
    """ECU hosts stepped in real time over any python-can bus (see :class:`RealtimeTransport`)."""

    def __init__(self, network: Network, ecus: Sequence[Ecu], connect: Connect, clock: WallClock | None = None,
                 record: bool = False, stall_monitor: bool = False, sent: SentLog | None = None) -> None:
        self.realtime = RealtimeTransport(network, ecus, connect, clock, record, stall_monitor, sent)
        super().__init__(self.realtime)

    @property
    def hosts(self) -> list[EcuHost]:
        return self.realtime.hosts

    @property
    def clock(self) -> WallClock:
        return self.realtime.clock

    def listen_for_bench(self, where: str, also: Iterable[int] = ()) -> None:
        """Before tick 0, on the recorder endpoint: stop with an error if another bench is on the bus
        (:func:`hil.own_frames.listen_for_bench`); ``also``: more frame ids this bench sends (its
        ECU processes')."""
        own = {slot.frame_id for h in self.hosts for slot in h.tx.slots} | set(also)
        assert self.realtime.recorder_bus is not None, "listening needs the recorder endpoint (record=True)"
        listen_for_bench(self.realtime.recorder_bus, self.realtime.network, own, where,
                         lambda: self.clock.now_ns() / 1e9)

    def foreign_senders(self) -> list[dict]:
        """The frames of the hosts' own messages from another sender (the DUT verdict's entries)."""
        return [e for h in self.hosts if h.own is not None for e in h.own.report()]
