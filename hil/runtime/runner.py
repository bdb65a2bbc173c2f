"""Run one vehicle over one cycle on the lockstep bench and collect the results."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import can
import numpy as np

from hil.buses.connect import python_can_connect
from hil.runtime import processes
from hil.runtime.bench_control import BenchEcu
from hil.runtime.clock import WallClock
from hil.cycles import Cycle, load_cycle
from hil.dut import above_trace_kph, default_dut, verdict
from hil.ecu import Ecu
from hil.faults.observer import FaultObserver
from hil.faults import FaultInjector, FaultSpec, check_fault_times
from hil.runtime.reaction_latency import ReactionMeter
from hil.network import Network
from hil.node_leave import LeaveWatch
from hil.own_frames import SentLog, UnknownIds
from hil.paths import DBC_DEFAULT
from hil.results import RunResult
from hil.errors import HilError
from hil.runtime.direct import DirectRun
from hil.runtime.ecu_process import EcuRun, child_main
from hil.runtime.lockstep import LockstepRun
from hil.runtime.realtime import RealtimeRun
from hil.traces import TraceHeader
from hil.traces.logset import open_logs
from hil.vehicles import Vehicle

Listener = Callable[[can.Message], None]


def _logs(paths: Sequence[str | Path], vehicle: Vehicle, cycle: Cycle, network: Network, time_base: str):
    """The run's logs (a listener, or None without ``paths``), closed when the ``with`` ends."""
    return open_logs(paths, TraceHeader(vehicle.name, cycle.name, str(network.path), time_base))


def run_lockstep(vehicle: Vehicle, cycle: Cycle, network: Network, logs: Sequence[str | Path] = (),
                 progress: Callable[[float], None] | None = None, bitrate_bps: int | None = None,
                 faults: Sequence[FaultSpec] | FaultInjector = (), listeners: Sequence[Listener] = (),
                 substitute: Sequence[Ecu] = (), metrics: bool = True) -> RunResult:
    """One lockstep run; every frame goes over the bus and into each log (and a modelled wire).

    ``faults`` are injected between the hosts and the bus (the result's ``faults`` says what the DUT
    did about each); ``listeners`` see every frame; ``substitute`` replaces the vehicle's ECUs of the
    same nodes (a scripted driver); ``metrics=False`` skips the vehicle's metrics (runs that are no
    drive cycle)."""
    ecus = _ecus(vehicle, cycle, network, substitute)
    injector, observer, ecus = _fault_session(network, faults, ecus, cycle.duration_s)
    with LockstepRun(network, ecus, bitrate_bps=bitrate_bps, faults=injector) as run, \
            _logs(logs, vehicle, cycle, network, "virtual") as listener:
        for extra in ([listener] if listener is not None else []) + ([observer] if observer else []) + list(listeners):
            run.add_listener(extra)
        history = run.run(cycle.duration_s, progress)
    dut = _dut(network, run.hosts, run.duration_s, injector)
    return _result(vehicle, cycle, "lockstep", history.arrays(), run.timing(), metrics, observer, dut)


def run_direct(vehicle: Vehicle, cycle: Cycle, network: Network,
               progress: Callable[[float], None] | None = None, metrics: bool = True) -> RunResult:
    """One run on the direct path (``--no-bus``): the same ECUs and schedule as :func:`run_lockstep`,
    values handed over without frames, so there is nothing to log, time on a wire or inject into."""
    with DirectRun(network, _ecus(vehicle, cycle, network)) as run:
        history = run.run(cycle.duration_s, progress)
    return _result(vehicle, cycle, "direct", history.arrays(), run.timing(), metrics)


def _result(vehicle: Vehicle, cycle: Cycle, mode: str, arrays, timing: dict, metrics: bool = True,
            observer: FaultObserver | None = None, dut: dict | None = None) -> RunResult:
    metrics_, misses, notes = _metrics(vehicle, arrays, cycle) if metrics else ({}, 0, [])
    reactions = [r for node in (dut or {}).get("nodes", {}).values() for r in node["reactions"]]
    if dut is not None:
        dut["max_above_trace_kph"] = above_trace_kph(arrays)
    return RunResult(vehicle.name, cycle.name, mode, metrics_, misses, timing, arrays,
                     faults=observer.report(reactions) if observer else None, notes=notes, dut=dut)


def _dut(network: Network, hosts: Sequence, end_s: float, injector: FaultInjector | None,
         nodes: Sequence[str] | None = None, foreign: Sequence[dict] = (),
         stalls_s: Sequence[tuple[float, float]] | None = None,
         misses: Sequence[tuple[str, float, float]] = ()) -> dict:
    """The run's ``dut`` block (:mod:`hil.dut`) from the hosts' receivers and reactions."""
    reports = [h.rx_report(end_s) for h in hosts]
    reactions = [e.to_json() for h in hosts for e in h.reactions]
    specs = [a.spec for a in injector.faults] if injector is not None else []
    return verdict(network, default_dut(network) if nodes is None else nodes, reports, reactions, specs,
                   foreign, stalls_s, misses=misses)


def _ecus(vehicle: Vehicle, cycle: Cycle, network: Network, substitute: Sequence[Ecu] = ()) -> list[Ecu]:
    ecus = list(vehicle.build_ecus(cycle))
    if "BENCH_Control" in network.by_name:
        ecus.append(BenchEcu(cycle.name))
    by_node = {e.node: e for e in substitute}
    return [by_node.pop(e.node, e) for e in ecus] + list(by_node.values())


def _fault_session(network: Network, faults: Sequence[FaultSpec] | FaultInjector, ecus: list[Ecu],
                   duration_s: float):
    """``(injector, observer, ecus with the DUT observed)``, or ``(None, None, ecus)`` without faults.
    ``faults`` may be a ready injector (one with test frames scheduled, say); every fault must start
    before the run's end (``duration_s``)."""
    if isinstance(faults, FaultInjector):
        injector = faults
    elif not faults:
        return None, None, ecus
    else:
        check_fault_times(faults, duration_s)
        injector = FaultInjector(network, faults)
    observer = FaultObserver(network, injector)
    return injector, observer, observer.wrap(ecus)


DID_NOT_MOVE = "the vehicle did not move: per-km results are null (run a longer segment)"


def _nan_to_none(value):
    if isinstance(value, dict):
        return {k: _nan_to_none(v) for k, v in value.items()}
    return None if isinstance(value, float) and math.isnan(value) else value


def _metrics(vehicle: Vehicle, arrays, cycle: Cycle) -> tuple[dict, int, list[str]]:
    """``(metrics, trace misses, notes)``. A figure that cannot be had is null: every per-km figure
    of a car that did not move (NaN distance, noted), every figure of a node that ran outside."""
    try:
        metrics, misses = vehicle.metrics(arrays, cycle)
    except ValueError as exc:  # the catalog's way to say "these results do not exist"
        raise HilError(f"{vehicle.name} on {cycle.name}: {exc}") from None
    notes = []
    distance = metrics.get("distance_km")
    if isinstance(distance, float) and math.isnan(distance):
        metrics = {**metrics, "distance_km": 0.0}
        notes.append(DID_NOT_MOVE)
    return _nan_to_none(metrics), misses, notes


def run_realtime(vehicle: Vehicle, cycle: Cycle, network: Network, interface: str, channel: str,
                 duration_s: float | None = None, logs: Sequence[str | Path] = (),
                 progress: Callable[[float], None] | None = None, faults: Sequence[FaultSpec] | FaultInjector = (),
                 listeners: Sequence[Listener] = (), substitute: Sequence[Ecu] = (),
                 metrics: bool = True, stall_monitor: bool = True) -> RunResult:
    """All the vehicle's ECUs in this process, paced by the wall clock, over a python-can bus.

    ``faults``, ``listeners``, ``substitute`` and ``metrics`` as for :func:`run_lockstep`; the faults'
    times and the frames the listeners get are stamped in run time (tick 0 = 0 s). ``stall_monitor``:
    canaries beside the run tell the deadline misses stalls explain from the others."""
    ecus = _ecus(vehicle, cycle, network, substitute)
    duration = cycle.duration_s if duration_s is None else min(duration_s, cycle.duration_s)
    injector, observer, ecus = _fault_session(network, faults, ecus, duration)
    clock, sent = WallClock(), SentLog()
    connect = python_can_connect(interface, channel, sent)
    if injector is not None:
        connect = injector.wrap(connect, clock)
    with RealtimeRun(network, ecus, connect, clock=clock, record=True, stall_monitor=stall_monitor,
                     sent=sent) as run, _logs(logs, vehicle, cycle, network, "wall") as listener:
        run.listen_for_bench(f"{interface}:{channel}")
        run.add_listener(ReactionMeter(network), report="reaction_latency")
        if listener is not None:
            run.add_listener(listener)
        t0 = clock.now_ns() + START_MARGIN_NS
        unknown = UnknownIds(network, sent)
        extra = ([observer] if observer else []) + list(listeners) + [unknown]
        run.add_listener(_run_time_stamps(extra, clock, t0))
        if injector is not None:
            injector.t0_ns = t0
        history = run.run(duration, progress, t0_ns=t0)
        stalls = run.transport.stalls()
    timing = run.timing()
    timing["bus"] = f"{interface}:{channel}"
    dut = _dut(network, run.hosts, run.duration_s, injector, foreign=run.foreign_senders() + unknown.report(),
               stalls_s=_run_seconds(stalls), misses=_miss_seconds(run.transport.timing_recorder.misses))
    return _result(vehicle, cycle, "realtime", history.arrays(), timing, metrics, observer, dut)


def _miss_seconds(misses) -> list[tuple[str, float, float]]:
    """Deadline misses (:class:`hil.runtime.stall_monitor.Miss`, ns after tick 0) as ``(node, due_s, late_s)``."""
    return [(m.node, m.due_ns / 1e9, m.late_ns / 1e9) for m in misses]


def _run_seconds(stalls) -> list[tuple[float, float]] | None:
    """Machine stalls in run time (``RealtimeTransport.stalls``) as ``(start, end)`` in seconds."""
    return None if stalls is None else [(s.start_ns / 1e9, s.end_ns / 1e9) for s in stalls]


#: real time: tick 0 this far after the hosts are up, so the faults and listeners share its origin
START_MARGIN_NS = 20_000_000


def _run_time_stamps(listeners: Sequence[Listener], clock: WallClock, t0_ns: int) -> Listener:
    """One listener handing each frame on as a copy stamped in run time (when the recorder took it)."""
    def stamp(msg: can.Message) -> None:
        copy = can.Message(timestamp=(clock.now_ns() - t0_ns) / 1e9, arbitration_id=msg.arbitration_id,
                           is_extended_id=msg.is_extended_id, data=msg.data, check=False)
        for listener in listeners:
            listener(copy)
    return stamp


def run_processes(vehicle: Vehicle, cycle: Cycle, network: Network, interface: str, channel: str,
                  duration_s: float, child: EcuRun, without: Sequence[str] = (),
                  logs: Sequence[str | Path] = (), progress: Callable[[float], None] | None = None,
                  stall_monitor: bool = True, faults: Sequence[FaultSpec] = (),
                  outside_faults: Sequence[FaultSpec] = ()) -> RunResult:
    """Every ECU its own ``hil ecu`` process; this process is the BENCH node (start frame, logs).

    A node left ``without`` runs outside (its figures are null); a node none of whose frames reached
    the bench is named in ``silent_nodes``. ``stall_monitor``: the bench's canaries (the children run
    none) explain the misses of every process. ``faults``: each child injects those acting at its node
    (:class:`hil.runtime.processes.ProcessFaults`); the result's ``faults`` as for :func:`run_realtime`.
    ``outside_faults``: faults injected outside the bench (a ``hil gateway``), which the DUT verdict
    takes for expected."""
    if interface == "virtual":
        raise HilError("--processes needs a bus that crosses processes (udp_multicast, socketcan, hardware)")
    ecus = {e.node: e for e in vehicle.build_ecus(cycle)}
    unknown = [n for n in without if n not in ecus]
    if unknown:
        raise HilError(f"--without {unknown[0]}: not a node of {vehicle.name} (its nodes: {', '.join(ecus)})")
    base = replace(child, bus=interface, channel=channel, duration_s=duration_s, stall_monitor=False)
    session = processes.ProcessFaults(network, faults, list(ecus.values()), without, duration_s) if faults else None
    clock, sent = WallClock(), SentLog()
    connect = python_can_connect(interface, channel, sent)
    if session is not None:
        connect = session.bench.wrap(connect, clock)
    heard: Counter = Counter()
    leaves = LeaveWatch(network)
    with processes.workdir() as tmp:
        # with faults, silence is no end: a fault elsewhere may silence a node's inputs longer than
        # BENCH_SILENT_S (the bench ends its children: their duration, or killed)
        runs = [replace(base, node=n, faults=session.child_faults(n), bench_silent_s=0.0) if session else
                replace(base, node=n) for n in ecus if n not in without]
        children = processes.spawn(runs, Path(tmp), child_main)
        try:
            with RealtimeRun(network, [BenchEcu(cycle.name)], connect, clock=clock, record=True,
                             stall_monitor=stall_monitor, sent=sent) as run, \
                    _logs(logs, vehicle, cycle, network, "wall") as listener:
                run.listen_for_bench(f"{interface}:{channel}", also=[
                    network.message(name).frame_id for node, e in ecus.items() if node not in without for name in e.tx])
                run.add_listener(ReactionMeter(network), report="reaction_latency")
                run.add_listener(lambda msg: heard.update((msg.arbitration_id,)))
                run.add_listener(leaves)
                if listener is not None:
                    run.add_listener(listener)
                t0 = clock.now_ns() + START_MARGIN_NS
                unknown = UnknownIds(network, sent)
                run.add_listener(_run_time_stamps([unknown] + ([session.observer] if session else []), clock, t0))
                if session is not None:
                    session.bench.t0_ns = t0
                run.run(duration_s, progress, t0_ns=t0)
                parent = processes.child_report(run, session.bench if session else None)
                foreign = run.foreign_senders() + unknown.report()
                stalls = _run_seconds(run.transport.stalls())
            reports = processes.collect(children, timeout_s=duration_s + 60.0)
        finally:
            processes.stop(children)
    arrays, timing = processes.merge(parent, reports)
    arrays = _WithOutside(arrays, without)
    metrics, misses, notes = _metrics(vehicle, arrays, cycle)
    notes += [f"{node} ran outside the bench: the figures from its own accumulators are null" for node in without]
    if session is not None and session.observer.status_from_bus:
        notes.append("the DUT ran outside: each fault's detection is the first HVSC_Status frame not Ready "
                     "(a 100 ms cycle)")
    silent = [node for node, ecu in ecus.items()
              if not any(heard[network.message(name).frame_id] for name in ecu.tx)]
    timing.update({"bus": f"{interface}:{channel}", "wall_s": parent["timing"]["wall_s"]})
    dut = verdict(network, default_dut(network, without), [e for r in reports for e in r["rx_report"].values()],
                  [e for r in reports for e in r["reactions"]], [*faults, *outside_faults],
                  foreign + [e for r in reports for e in r["foreign_senders"]], stalls_s=stalls, left=leaves.left,
                  misses=[(node, due / 1e9, late / 1e9) for r in [parent, *reports]
                          for due, node, late, _ in r.get("misses", [])])
    reactions = [r for node in dut["nodes"].values() for r in node["reactions"]]
    dut["max_above_trace_kph"] = above_trace_kph(arrays)
    return RunResult(vehicle.name, cycle.name, "realtime", metrics, misses, timing, arrays, notes=notes,
                     silent_nodes=silent, faults=session.report(parent, reports, reactions) if session else None,
                     dut=dut)


class _WithOutside(dict):
    """History columns where every column of a node that ran outside reads as NaN: what an outside
    ECU keeps to itself (its accumulators) is unknown to the bench."""

    def __init__(self, columns: dict[str, np.ndarray], outside: Sequence[str]) -> None:
        super().__init__(columns)
        self.outside, self.n = set(outside), len(columns["t_s"])

    def __missing__(self, key: str) -> np.ndarray:
        if key.partition(".")[0] in self.outside:
            return np.full(self.n, np.nan)
        raise KeyError(key)


class Bench:
    """What a vehicle's table procedure may ask of the bench: cycles and runs."""

    def __init__(self, vehicle: Vehicle, network: Network | None = None,
                 progress_factory: Callable[[str, float], Callable[[float], None] | None] | None = None,
                 bus: bool = True) -> None:
        """``bus=False``: every run takes the direct path (``--no-bus``)."""
        self.vehicle = vehicle
        self.bus = bus
        self.network = network or Network.from_file(DBC_DEFAULT)
        self._progress = progress_factory or (lambda label, total: None)
        self._runs: dict[str, RunResult] = {}

    def cycle(self, name: str) -> Cycle:
        return load_cycle(name)

    def make_cycle(self, name: str, time_s, speed_m_per_s, grade=None) -> Cycle:
        """A synthetic cycle (performance tests); ``name`` may select a shift schedule."""
        t = np.asarray(time_s, dtype=float)
        return Cycle(name, t, np.asarray(speed_m_per_s, dtype=float),
                     np.zeros_like(t) if grade is None else np.asarray(grade, dtype=float))

    def run(self, cycle: str | Cycle) -> RunResult:
        """A lockstep (or direct) run of the bench's vehicle; runs of named cycles are done once and kept."""
        if isinstance(cycle, str) and cycle in self._runs:
            return self._runs[cycle]
        loaded = cycle if isinstance(cycle, Cycle) else load_cycle(cycle)
        progress = self._progress(f"{self.vehicle.name} {loaded.name}", loaded.duration_s)
        if self.bus:
            result = run_lockstep(self.vehicle, loaded, self.network, progress=progress)
        else:
            result = run_direct(self.vehicle, loaded, self.network, progress=progress)
        if isinstance(cycle, str):
            self._runs[cycle] = result
        return result
