"""``hil ecu NODE``: one ECU of a vehicle alone in this process, in real time, on any python-can bus.

It opens its bus, prints ``READY``, waits for the BENCH node's start frame
(BENCH_Control, RunState = Run) and then runs for ``--duration`` seconds, or
until the bus goes silent for it (none of the frames it receives for
``BENCH_SILENT_S``: the bench and its ECUs have stopped), or SIGTERM/SIGINT.
As it stops it sends one ``NODE_Leave`` frame (:mod:`hil.node_leave`): the reason (SIGTERM, SIGINT,
the end of its run) and its run time, which the bench's DUT verdict shows beside its silence.
``--report FILE`` then writes its history, receive statistics and timing as JSON.
``--fault``/``--scenario`` give the faults acting at its node (a message it sends, a
node fault naming it, babble); it wraps its endpoint with them, their times counted
from the bench's tick 0. The report then has the frames each affected
(``faults_affected``), and the DUT's report its status changes (``status_changes``).
"""

from __future__ import annotations

import json
import signal
import sys
from contextlib import contextmanager

import can

from hil.cli.common import print_json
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
from hil.runtime.runner import python_can_connect
from hil.runtime.realtime import RealtimeRun, realtime_priority
from hil.vehicles import load_vehicle

DEFAULT_CHANNELS = {"socketcan": "vcan0", "udp_multicast": "239.74.163.2"}
#: this long without any frame the ECU receives (its inputs come every 10-100 ms), the run is over
BENCH_SILENT_S = 1.0


def add_subparser(sub) -> None:
    p = sub.add_parser("ecu", help="run one ECU of a vehicle as its own real-time process",
                       description="One ECU of a vehicle alone in this process, in real time: it prints READY, "
                                   "waits for the bench's BENCH_Control start frame, runs, and stops with the "
                                   "bench (when nothing it receives arrives for 1 s) or on SIGTERM.")
    p.add_argument("node", metavar="NODE", help="DBC node: DRIVER, HVSC, ECM, MCU, GCU, BMS, TCM, VDS")
    p.add_argument("--vehicle", required=True, metavar="NAME", help="the vehicle whose ECU this is (see `hil list`)")
    p.add_argument("--cycle", default="udds", metavar="C",
                   help="the cycle the bench runs: udds, hwfet, us06 or a CSV path (default udds); the driver "
                        "follows it, the gearbox takes its shift schedule")
    p.add_argument("--bus", default="udp_multicast", metavar="INTERFACE",
                   help="python-can interface: udp_multicast (default), socketcan, or hardware")
    p.add_argument("--channel", default=None, metavar="CH",
                   help="bus channel (default: vcan0 for socketcan, 239.74.163.2 for udp_multicast)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="run at most S seconds (default: the cycle's length)")
    p.add_argument("--set", dest="overrides", action="append", metavar="KEY.PATH=VALUE",
                   help="override a vehicle-file value, as for the bench (repeatable)")
    p.add_argument("--dbc", default=str(DBC_DEFAULT), metavar="FILE", help="network definition")
    p.add_argument("--report", default=None, metavar="FILE.json",
                   help="write history, receive statistics and timing as JSON (default: the timing on stdout); "
                        "with it the caller judges the deadline misses, without it unexplained ones exit 1")
    p.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help="inject a fault acting at NODE (a message it sends, busoff:NODE, babble), as for `hil run`; "
                        "times from the bench's start; repeatable")
    p.add_argument("--scenario", action="append", default=[], metavar="FILE",
                   help="a YAML scenario file whose faults all act at NODE; repeatable")
    p.add_argument("--bench-silent", type=float, default=BENCH_SILENT_S, metavar="S",
                   help=f"take the bench for stopped after S s without a frame this ECU receives (default "
                        f"{BENCH_SILENT_S:g}; 0: never, the run ends at --duration or SIGTERM). The bench's own "
                        "children get 0 in a run with faults: a fault may silence their inputs longer")
    p.add_argument("--no-stall-monitor", action="store_true",
                   help="run no stall canaries (the bench runs them for its children); then every deadline "
                        "miss counts as unexplained")
    p.set_defaults(func=_do_ecu)


def _do_ecu(args) -> int:
    vehicle = load_vehicle(args.vehicle, parse_overrides(args.overrides))
    network = Network.from_file(args.dbc)
    cycle = load_cycle(args.cycle)
    ecus = {e.node: e for e in vehicle.build_ecus(cycle)}
    if args.node not in ecus:
        raise HilError(f"vehicle {vehicle.name} has no ECU {args.node!r} (its nodes: {', '.join(ecus)})")
    check_duration(args.duration, common_tick_ns(network, [ecus[args.node]]))
    duration = min(args.duration or cycle.duration_s, cycle.duration_s)
    if args.bench_silent < 0:
        raise HilError(f"--bench-silent {args.bench_silent:g}: expected seconds >= 0 (0: never)")
    specs = fault_specs(args.fault, args.scenario, network)
    faults_at(specs, network, [args.node])
    check_fault_times(specs, duration)
    injector = FaultInjector(network, specs)
    observer = FaultObserver(network, injector)
    ecu = observer.wrap([ecus[args.node]])[0]  # the DUT's status changes go into the report
    clock, sent = WallClock(), SentLog()
    connect = python_can_connect(args.bus, args.channel or DEFAULT_CHANNELS.get(args.bus, "hil"), sent)
    start_bus = connect("START", frozenset({network.message("BENCH_Control").frame_id}))
    with RealtimeRun(network, [ecu], injector.wrap(connect, clock) if specs else connect, clock=clock,
                     stall_monitor=not args.no_stall_monitor, sent=sent) as run:
        print("READY", flush=True)
        realtime_priority()  # wait at the run's priority: on one CPU the started ECUs would starve this one
        watch = BenchWatch(run, lambda: bool(specs) and injector.offline(args.node), args.bench_silent)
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
            announce_leave(run, network, args.node, watch.signal, (run.clock.now_ns() - t0) / 1e9)
        report = child_report(run, injector, observer)
    if args.report:
        with open(args.report, "w") as f:
            json.dump(report, f)
        sys.stdout.flush()
        return 0
    print_json(report["timing"])
    sys.stdout.flush()
    return unexplained_misses_status(report["timing"]) if t0 is not None else 0


def announce_leave(run: RealtimeRun, network: Network, node: str, signum: int | None, t_s: float) -> None:
    """Send the node's ``NODE_Leave`` frame (:mod:`hil.node_leave`): why it stops, at which run time."""
    reason = {signal.SIGTERM: SIGTERM, signal.SIGINT: SIGINT}.get(signum, END_OF_RUN)  # type: ignore[call-overload]
    frame = leave_frame(network, node, reason, t_s)
    if frame is not None and run.hosts:
        try:
            run.hosts[0].bus.send(frame)
        except can.CanError:  # a bus already gone: the silence says it
            pass


def unexplained_misses_status(timing: dict) -> int:
    """1 (after one ``hil: error:`` line) for deadline misses no machine stall explains; explained ones pass."""
    unexplained = timing.get("deadline_misses_unexplained", 0)
    if not unexplained:
        return 0
    explained = timing.get("deadline_misses", 0) - unexplained
    print(f"hil: error: {unexplained} deadline miss(es) no machine stall explains "
          f"({explained} explained; stall monitor: {timing.get('stall_monitor')})", file=sys.stderr)
    return 1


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
