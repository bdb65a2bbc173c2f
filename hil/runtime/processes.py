"""One process per ECU: ``hil ecu NODE`` children started together by the BENCH node.

Start: every child opens its bus and prints ``READY``; the parent then starts
its own real-time run, whose BENCH_Control frame (RunState = Run, ElapsedTime)
is each child's time zero. At the end each child writes its history, receive
statistics and timing as JSON, and the parent merges them into one result.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import can
import numpy as np

from hil.runtime.bench_control import RUN
from hil.errors import HilError
from hil.network import Network
from hil.runtime.realtime import RealtimeRun
from hil.runtime.realtime_timing import miss_list
from hil.runtime.schedule import to_ns
from hil.runtime.stall_monitor import Miss, Stall, timing_keys

START_TIMEOUT_S = 30.0


def wait_for_start(bus: can.BusABC, network: Network, clock, timeout_s: float = START_TIMEOUT_S,
                   cancelled=lambda: False) -> int | None:
    """Block until BENCH_Control says Run; returns the local clock time of the bench's tick 0 (ns),
    or None once ``cancelled()`` (asked every 0.5 s at most)."""
    control = network.message("BENCH_Control")
    values: dict = {}
    deadline = clock.now_ns() + to_ns(timeout_s)
    while clock.now_ns() < deadline:
        if cancelled():
            return None
        msg = bus.recv(0.5)
        if msg is None or msg.arbitration_id != control.frame_id:
            continue
        if control.codec.decode(msg.data, values) >= 0 and values.get("RunState") == RUN:
            return clock.now_ns() - to_ns(values["ElapsedTime"])
    raise HilError(f"no BENCH_Control start frame within {timeout_s:g} s")


def child_report(run: RealtimeRun) -> dict:
    """History, timing, receive statistics, and for :func:`merge` every deadline miss and stall (ns, run time)."""
    history = {k: v.tolist() for k, v in run.history.arrays().items()}
    transport = run.realtime
    stalls = transport.stalls()
    return {"history": history, "timing": run.timing(),
            "stats": {h.node: vars(h.stats) for h in run.hosts},
            "misses": [[m.due_ns, m.node, m.late_ns, m.cpu] for m in transport.timing_recorder.misses],
            "stalls": None if stalls is None else [[s.cpu, s.start_ns, s.end_ns] for s in stalls],
            "stall_monitor": transport.monitor_description(),
            "steal_ms": None if transport.monitor is None else transport.monitor.steal}


def spawn(nodes: Sequence[str], argv_common: Sequence[str], workdir: Path) -> list[tuple[str, subprocess.Popen, Path]]:
    children = []
    for node in nodes:
        out = workdir / f"{node}.json"
        cmd = [sys.executable, "-m", "hil.cli", "ecu", node, *argv_common, "--report", str(out)]
        children.append((node, subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True), out))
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
