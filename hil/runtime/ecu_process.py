"""One ECU of a vehicle alone in this process, in real time: what ``hil ecu NODE`` runs, and each
child of a run in processes (:func:`hil.runtime.runner.run_processes`), which gets its
:class:`EcuRun` itself, not a command line.

It opens its bus, prints ``READY``, waits for the BENCH node's start frame (BENCH_Control,
RunState = Run) and then runs for ``duration_s``, or until the bus goes silent for it (none of the
frames it receives for ``bench_silent_s``: the bench and its ECUs have stopped), or SIGTERM/SIGINT.
As it stops it sends one ``NODE_Leave`` frame (:mod:`hil.node_leave`). Its report has its history,
receive statistics and timing (:func:`hil.runtime.processes.child_report`).
"""

from __future__ import annotations

import json
import signal
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import can

from hil.buses.channels import DEFAULT_CHANNELS
from hil.cycles import check_duration, load_cycle
from hil.ecu import common_tick_ns
from hil.errors import HilError
from hil.faults import FaultInjector, check_fault_times, fault_specs
from hil.faults.observer import FaultObserver
from hil.network import Network
from hil.node_leave import END_OF_RUN, SIGINT, SIGTERM, leave_frame
from hil.overrides import parse_overrides
from hil.own_frames import SentLog
from hil.paths import DBC_DEFAULT
from hil.runtime.clock import WallClock
from hil.runtime.processes import child_report, faults_at, wait_for_start
from hil.runtime.realtime import RealtimeRun, realtime_priority
from hil.buses.connect import python_can_connect
from hil.vehicles import load_vehicle

#: this long without any frame the ECU receives (its inputs come every 10-100 ms), the run is over
BENCH_SILENT_S = 1.0


@dataclass(frozen=True)
class EcuRun:
    """What one ECU process runs: ``node`` of ``vehicle`` (with ``overrides``, ``--set`` items) for the
    bench's ``cycle`` on ``dbc``, over ``bus``/``channel`` (None: the bus's default), for at most
    ``duration_s`` (None: the cycle), with the ``faults`` and ``scenarios`` acting at its node;
    ``bench_silent_s`` 0: silence never ends it; ``stall_monitor``: run stall canaries."""

    vehicle: str
    node: str = ""
    cycle: str = "udds"
    overrides: tuple[str, ...] = ()
    dbc: str = str(DBC_DEFAULT)
    bus: str = "udp_multicast"
    channel: str | None = None
    duration_s: float | None = None
    faults: tuple[str, ...] = ()
    scenarios: tuple[str, ...] = ()
    bench_silent_s: float = BENCH_SILENT_S
    stall_monitor: bool = True


def run_ecu(spec: EcuRun) -> tuple[dict, bool]:
    """Run ``spec``: ``(report, started)``; ``started`` False when a signal came before the bench's start."""
    vehicle = load_vehicle(spec.vehicle, parse_overrides(list(spec.overrides)))
    network = Network.from_file(spec.dbc)
    cycle = load_cycle(spec.cycle)
    ecus = {e.node: e for e in vehicle.build_ecus(cycle)}
    if spec.node not in ecus:
        raise HilError(f"vehicle {vehicle.name} has no ECU {spec.node!r} (its nodes: {', '.join(ecus)})")
    check_duration(spec.duration_s, common_tick_ns(network, [ecus[spec.node]]))
    duration = min(spec.duration_s or cycle.duration_s, cycle.duration_s)
    if spec.bench_silent_s < 0:
        raise HilError(f"--bench-silent {spec.bench_silent_s:g}: expected seconds >= 0 (0: never)")
    specs = fault_specs(list(spec.faults), list(spec.scenarios), network)
    faults_at(specs, network, [spec.node])
    check_fault_times(specs, duration)
    injector = FaultInjector(network, specs)
    observer = FaultObserver(network, injector)
    ecu = observer.wrap([ecus[spec.node]])[0]  # the DUT's status changes go into the report
    clock, sent = WallClock(), SentLog()
    connect = python_can_connect(spec.bus, spec.channel or DEFAULT_CHANNELS.get(spec.bus, "hil"), sent)
    start_bus = connect("START", frozenset({network.message("BENCH_Control").frame_id}))
    with RealtimeRun(network, [ecu], injector.wrap(connect, clock) if specs else connect, clock=clock,
                     stall_monitor=spec.stall_monitor, sent=sent) as run:
        print("READY", flush=True)
        realtime_priority()  # wait at the run's priority: on one CPU the started ECUs would starve this one
        watch = BenchWatch(run, lambda: bool(specs) and injector.offline(spec.node), spec.bench_silent_s)
        try:
            with stop_on_signals(watch):
                t0 = wait_for_start(start_bus, network, run.clock, cancelled=lambda: watch.signal is not None)
        finally:
            start_bus.shutdown()
        if t0 is not None:
            injector.t0_ns = t0
            with stop_on_signals(watch):
                watch.heard()
                run.run(duration, t0_ns=t0, until=watch.stopped)
            injector.finish()
            announce_leave(run, network, spec.node, watch.signal, (run.clock.now_ns() - t0) / 1e9)
        return child_report(run, injector, observer), t0 is not None


def child_main(spec: EcuRun, report: Path) -> int:
    """A forked child of a run in processes: :func:`run_ecu`, its report written to ``report``; bad
    input one ``hil: error:`` line on stderr and exit 2, as the command line gives it."""
    try:
        out, _ = run_ecu(spec)
    except HilError as exc:
        print(f"hil: error: {exc}", file=sys.stderr)
        return 2
    with open(report, "w") as f:
        json.dump(out, f)
    sys.stdout.flush()
    return 0


def announce_leave(run: RealtimeRun, network: Network, node: str, signum: int | None, t_s: float) -> None:
    """Send the node's ``NODE_Leave`` frame (:mod:`hil.node_leave`): why it stops, at which run time."""
    reason = {signal.SIGTERM: SIGTERM, signal.SIGINT: SIGINT}.get(signum, END_OF_RUN)  # type: ignore[call-overload]
    frame = leave_frame(network, node, reason, t_s)
    if frame is not None and run.hosts:
        try:
            run.hosts[0].bus.send(frame)
        except can.CanError:  # a bus already gone: the silence says it
            pass


class BenchWatch:
    """``stopped()``: the bus went silent for ``BENCH_SILENT_S`` (nothing this ECU receives arrived:
    the bench and its ECUs have stopped) or a signal came. It reads the ECU's own receive counts, so
    it opens no socket of its own (on a bus without kernel filters that one would take every frame).
    While ``offline()`` (an injected bus-off) the silence is the fault's, not the bench's end."""

    def __init__(self, run: RealtimeRun, offline=lambda: False, silent_s: float = BENCH_SILENT_S) -> None:
        """``silent_s`` 0: silence never ends the run."""
        self.run, self.offline, self.silent_s = run, offline, silent_s
        self.signal: int | None = None
        self.reason: str | None = None
        self.heard()

    def heard(self) -> None:
        self.last_count = self._received()
        self.last_heard_ns = self.run.clock.now_ns()

    def _received(self) -> int:
        return sum(h.stats.accepted + h.stats.rejected for h in self.run.hosts)

    def stopped(self) -> bool:
        now, count = self.run.clock.now_ns(), self._received()
        if count != self.last_count or self.offline():
            self.last_count, self.last_heard_ns = count, now
        if self.signal is not None:
            self.reason = signal.Signals(self.signal).name
        elif self.silent_s and now - self.last_heard_ns > self.silent_s * 1e9:
            self.reason = f"nothing received for {self.silent_s:g} s"
        return self.reason is not None


@contextmanager
def stop_on_signals(watch: BenchWatch):
    """SIGTERM and SIGINT end the run at the next check, so the report is still written."""
    def note(signum, frame):
        watch.signal = signum
    previous = {s: signal.signal(s, note) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
