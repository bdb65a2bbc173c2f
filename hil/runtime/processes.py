"""One process per ECU: ``hil ecu NODE`` children started together by the BENCH node.

Start: every child opens its bus and prints ``READY``; the parent then starts
its own real-time run, whose BENCH_Control frame (RunState = Run, ElapsedTime)
is each child's time zero. At the end each child writes its history, receive
statistics and timing as JSON, and the parent merges them into one result.

Faults (:class:`ProcessFaults`): the parent parses and checks the specs, and
gives each child those that act at its node (a message's sender, a node
kind's node; babble to all) as ``--fault`` options; each child wraps its own
endpoint in a ``FaultyBus``, on run time from its time zero, and reports how
many frames each fault took or changed. The fault observer runs in the parent:
it sees the bus through the parent's recorder, and the DUT's status changes
(the controller's view) come in the DUT child's report; a DUT that runs outside
(``--without HVSC``) is seen on the bus only (``HVSC_Status``).
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

import can
import numpy as np

from hil.runtime.bench_control import RUN
from hil.runtime.clock import stamp_age_ns
from hil.ecu import Ecu
from hil.errors import HilError
from hil.faults import NODE, REGISTRY, FaultInjector, FaultSpec, FaultSpecError, check_fault_times
from hil.faults.observer import STATUS_MESSAGE, FaultObserver
from hil.network import Network
from hil.runtime.forked import ForkedCommand
from hil.runtime.realtime import RealtimeRun
from hil.runtime.realtime_timing import miss_list
from hil.runtime.schedule import to_ns
from hil.runtime.stall_monitor import Miss, Stall, timing_keys

START_TIMEOUT_S = 30.0
BENCH = "BENCH"
#: a start frame's kernel receive stamp (``msg.timestamp``, epoch s on socketcan and udp_multicast) this
#: much older than our reading of it at most is trusted; else (another clock, a replay) our reading is
MAX_STAMP_AGE_NS = 50_000_000


def received_ns(msg: can.Message, now_ns: int) -> int:
    """When ``msg`` reached this host on the local clock (``now_ns``: when we read it). The kernel stamps
    a frame on arrival; reading it may come a scheduler slice later, differently in each process, so the
    stamp, not the reading, puts every process's tick 0 at the same instant."""
    age_ns = stamp_age_ns(msg.timestamp)
    return now_ns - age_ns if 0 <= age_ns <= MAX_STAMP_AGE_NS else now_ns


class StartWatch:
    """Finds the bench's start in the frames it is shown: the first BENCH_Control with RunState = Run."""

    def __init__(self, network: Network) -> None:
        self.control = network.message("BENCH_Control")
        self._values: dict = {}

    def t0_ns(self, msg: can.Message, now_ns: int) -> int | None:
        """The bench's tick 0 on the local clock (``now_ns``: when ``msg`` came), if ``msg`` starts the run."""
        if msg.arbitration_id != self.control.frame_id or self.control.codec.decode(msg.data, self._values) < 0:
            return None
        return now_ns - to_ns(self._values["ElapsedTime"]) if self._values.get("RunState") == RUN else None


def wait_for_start(bus: can.BusABC, network: Network, clock, timeout_s: float = START_TIMEOUT_S,
                   cancelled=lambda: False) -> int | None:
    """Block until BENCH_Control says Run; returns the local clock time of the bench's tick 0 (ns),
    or None once ``cancelled()`` (asked every 0.5 s at most)."""
    watch = StartWatch(network)
    deadline = clock.now_ns() + to_ns(timeout_s)
    while clock.now_ns() < deadline:
        if cancelled():
            return None
        msg = bus.recv(0.5)
        t0 = None if msg is None else watch.t0_ns(msg, received_ns(msg, clock.now_ns()))
        if t0 is not None:
            return t0
    raise HilError(f"no BENCH_Control start frame within {timeout_s:g} s")


def faults_at(specs: Sequence[FaultSpec], network: Network, nodes: Sequence[str]) -> dict[str, list[int]]:
    """``{node: indices of the specs acting at its endpoint}`` over ``nodes`` (the ones run here);
    a spec acting at none of them (its sender runs outside) is an error."""
    routes: dict[str, list[int]] = {n: [] for n in nodes}
    for i, spec in enumerate(specs):
        acts = REGISTRY[spec.kind].acts_at(spec, network)
        at = [n for n in nodes if acts is None or n in acts]
        if not at:
            raise FaultSpecError.of(spec, f"acts at {', '.join(sorted(acts or ()))}, which this run does not "
                                          f"host (it hosts {', '.join(nodes)}): inject it in the process of "
                                          "that node (`hil ecu NODE --fault`) or in a `hil gateway` in front of it")
        for n in at:
            routes[n].append(i)
    return routes


class ProcessFaults:
    """The faults of a run in processes: each node's share, the bench's own injector, the merged report."""

    def __init__(self, network: Network, specs: Sequence[FaultSpec], ecus: Sequence[Ecu],
                 outside: Sequence[str], duration_s: float) -> None:
        """``ecus``: every ECU of the vehicle (those ``outside`` run elsewhere); BENCH is the parent."""
        check_fault_times(specs, duration_s)
        self.specs = list(specs)
        for spec in self.specs:
            if REGISTRY[spec.kind].target == NODE and spec.target in outside:
                raise FaultSpecError.of(spec, f"{spec.target} runs outside the bench (--without): inject it in "
                                              "that process or in a `hil gateway` in front of it")
        self.routes = faults_at(self.specs, network, [e.node for e in ecus if e.node not in outside] + [BENCH])
        self.injector = FaultInjector(network, self.specs)  # the report's: its counts are the processes' sums
        dut_outside = any(e.node in outside and STATUS_MESSAGE in e.tx for e in ecus)
        self.observer = FaultObserver(network, self.injector, status_from_bus=dut_outside)
        self.observer.wrap(ecus)  # only to name the DUT's inputs in the diagnoses
        self.bench = FaultInjector(network, [self.specs[i] for i in self.routes[BENCH]])

    def child_faults(self, node: str) -> tuple[str, ...]:
        """The specs of the faults acting at ``node``, for its ECU process."""
        return tuple(str(self.specs[i]) for i in self.routes[node])

    def report(self, parent: dict, reports: Sequence[dict], reactions: Sequence[dict] = ()) -> list[dict]:
        """The ``faults`` block: frames affected summed over the processes, the DUT's changes from its child."""
        counts = [0] * len(self.specs)
        for r in [parent, *reports]:
            for node in r["nodes"]:
                for i, n in zip(self.routes.get(node, ()), r.get("faults_affected", ())):
                    counts[i] += n
            if not self.observer.status_from_bus:
                self.observer.changes += [tuple(c) for c in r.get("status_changes", ())]
        for fault, n in zip(self.injector.faults, counts):
            fault.frames_affected = n
        return self.observer.report(reactions)


def child_report(run: RealtimeRun, injector: FaultInjector | None = None,
                 observer: FaultObserver | None = None) -> dict:
    """History, timing, receive statistics, and for :func:`merge` every deadline miss and stall (ns, run time);
    with ``injector`` the frames each of its faults affected, with ``observer`` the DUT's status changes."""
    history = {k: v.tolist() for k, v in run.history.arrays().items()}
    transport = run.realtime
    stalls = transport.stalls()
    return {"nodes": [h.node for h in run.hosts], "history": history, "timing": run.timing(),
            "faults_affected": [f.frames_affected for f in injector.faults] if injector else [],
            "status_changes": observer.changes if observer else [],
            "stats": {h.node: dataclasses.asdict(h.stats) for h in run.hosts},
            "rx_report": {h.node: h.rx_report(run.duration_s) for h in run.hosts},
            "reactions": [e.to_json() for h in run.hosts for e in h.reactions],
            "foreign_senders": run.foreign_senders(),
            "misses": [[m.due_ns, m.node, m.late_ns, m.cpu] for m in transport.timing_recorder.misses],
            "stalls": None if stalls is None else [[s.cpu, s.start_ns, s.end_ns] for s in stalls],
            "stall_monitor": transport.monitor_description(),
            "steal_ms": None if transport.monitor is None else transport.monitor.steal}


def spawn(runs: Sequence, workdir: Path, entry) -> list[tuple[str, ForkedCommand, Path]]:
    """A forked child for each ECU run (:class:`hil.runtime.ecu_process.EcuRun`), ``entry(run, report)``
    (:func:`hil.runtime.ecu_process.child_main`) in it; back once all are READY."""
    children = []
    for spec in runs:
        out = workdir / f"{spec.node}.json"
        children.append((spec.node, ForkedCommand(lambda _, spec=spec, out=out: entry(spec, out), [f"ecu {spec.node}"]),
                         out))  # forked: no second start-up of Python
    for node, proc, _ in children:
        line = proc.stdout.readline().strip()
        if line != "READY":
            err = proc.communicate(timeout=10)[1].strip().splitlines()
            stop(children)
            raise HilError(f"ECU process {node} did not start: {err[-1] if err else 'no output'}")
    return children


def stop(children) -> None:
    for _, proc, _ in children:
        if proc.poll() is None:
            proc.kill()


def collect(children, timeout_s: float) -> list[dict]:
    reports = []
    for node, proc, out in children:
        try:
            _, err = proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            stop(children)
            raise HilError(f"ECU process {node} did not finish") from None
        if proc.returncode != 0:
            stop(children)
            lines = err.strip().splitlines()
            raise HilError(f"ECU process {node} failed: {lines[-1] if lines else proc.returncode}")
        reports.append(json.loads(out.read_text()))
    return reports


def merge(parent: dict, reports: list[dict]) -> tuple[dict[str, np.ndarray], dict]:
    """One history and one timing block from the parent's and the children's reports."""
    columns: dict[str, list] = {}
    for r in [parent, *reports]:
        columns.update(r["history"])
    n = min(len(v) for v in columns.values())
    arrays = {k: np.asarray(v[:n], dtype=float) for k, v in columns.items()}
    timing = {"messages": {}, "activation_late_p99_ms": {}}
    for r in [parent, *reports]:
        t = r["timing"]
        timing["messages"].update(t["messages"])
        timing["activation_late_p99_ms"].update(t["activation_late_p99_ms"])
        if "reaction_latency" in t:
            timing["reaction_latency"] = t["reaction_latency"]  # only the parent (the recorder) measures it
        for key in ("activations", "frames_lost", "frames_rejected", "frames_received", "bus_load_pct"):
            timing[key] = timing.get(key, 0) + t.get(key, 0)
    misses = sorted((Miss(*m) for r in [parent, *reports] for m in r.get("misses", [])), key=lambda m: m.due_ns)
    stalls = parent.get("stalls")  # the bench's canaries watched the whole machine
    timing["deadline_miss_list"] = miss_list(misses)
    timing.update(timing_keys(misses, None if stalls is None else [Stall(*s) for s in stalls],
                              parent.get("stall_monitor", ""), parent.get("steal_ms")))
    timing["processes"] = 1 + len(reports)
    return arrays, timing


def workdir() -> tempfile.TemporaryDirectory:
    return tempfile.TemporaryDirectory(prefix="hil-ecus-")
