"""The one tick loop: every runtime is this loop over a transport.

A transport decides how time passes and how values travel between the ECUs:
frames on a lockstep bus (``lockstep.py``), values handed over directly
(``direct.py``) or frames on a wall-clock python-can bus (``realtime.py``).
The loop owns what they share: the tick grid and which node is due when, the
step-error wrap, history snapshots, progress, ``until``, the wall time, the
timing block and close. Instruments are listeners: frame listeners (logs, the
fault observer, the reaction meter) see every frame the transport carries;
tick listeners run after every tick's activations (the history recorder is
one; a replay's stimulus player is another, sending the recorded frames due
before the next tick).

Phases (:mod:`hil.phases`): a node is due at tick k when
``(k - phase_ticks) % every == 0`` and runs ``offset_ns`` into the tick. The
due nodes of a tick run in groups of equal offset, in offset order; before a
group with an offset the transport's ``begin_phase`` carries what the earlier
groups sent (and, in real time, waits for the group's instant), so a frame
reaches every node activated strictly later.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Protocol

import can
from mypy_extensions import mypyc_attr

from hil.runtime.clock import WallClock
from hil.ecu import Ecu
from hil.errors import HilError, StepError
from hil.results import History
from hil.runtime.schedule import to_ns

Progress = Callable[[float], None]
FrameListener = Callable[[can.Message], None]
#: ``listener(k, t_s)`` after tick k
TickListener = Callable[[int, float], None]
#: ``activate(k, t_s)``: the node takes what arrived, steps and sends what is due
Activate = Callable[[int, float], None]
#: the nodes due at one instant of a tick: ``(offset_ns, ((node, activate), ...))``
Group = tuple[int, tuple]

#: how often a run's ``until()`` is asked (s)
UNTIL_EVERY_S = 0.05
#: progress is reported this many times a run
PROGRESS_STEPS = 200
#: the due nodes of every tick phase are precomputed up to this many ticks (else each tick filters)
MAX_PHASES = 10_000


class Node(Protocol):
    """One ECU as a transport runs it."""

    node: str
    ecu: Ecu
    every: int  # steps every this many ticks
    phase_ticks: int  # from this tick on
    offset_ns: int  # this far into its ticks


class Transport(Protocol):
    """How time passes and values travel; the loop calls it in this order:
    ``start``; per tick ``begin_tick``, then per group of due nodes (by offset) ``begin_phase`` (offsets
    above 0 only) and each node's activation, then ``end_tick``; ``finish`` after the last tick; ``stop``
    always (after an error too)."""

    tick_ns: int
    nodes: Sequence[Node]
    #: exceptions of an activation that are the bus's failure (HilError), not the ECU's (StepError)
    bus_errors: tuple[type[BaseException], ...]
    #: measures the run's wall time; the run's tick 0 is at ``start``'s ``t0_ns`` on it
    wall_clock: WallClock
    #: after every tick's activations, or None
    end_tick: Callable[[], None] | None

    def activation(self, node: Node) -> Activate: ...
    def start(self, t0_ns: int) -> None: ...
    def stop(self) -> None: ...
    def begin_tick(self, k: int) -> None: ...
    def begin_phase(self, t_ns: int) -> None: ...  # run time of the group (tick start + offset)
    def finish(self, n_ticks: int) -> None: ...
    def add_listener(self, listener: FrameListener) -> None: ...
    def timing(self, duration_s: float, wall_s: float, reports: dict) -> dict: ...
    def close(self) -> None: ...


class HistoryRecorder:
    """A tick listener: every node's ``snapshot()`` into a :class:`History`, every ``save_interval`` ticks."""

    def __init__(self, history: History, nodes: Sequence[Node]) -> None:
        self.history = history
        self.snapshotters = [(n.node, n.ecu.snapshot) for n in nodes if hasattr(n.ecu, "snapshot")]

    def __call__(self, k: int, t_s: float) -> None:
        if k % self.history.save_interval == 0:
            self.history.record(t_s, {node: snap() for node, snap in self.snapshotters})


def due_phases(nodes: Sequence[Node], activations: Sequence[Activate]) -> tuple[int, list[tuple] | None]:
    """``(n, phases)``: ``phases[k % n]`` is :func:`due_groups` of tick k (``phases`` None when the
    pattern repeats too slowly to tabulate)."""
    n = math.lcm(*(node.every for node in nodes)) if nodes else 1
    if n > MAX_PHASES:
        return n, None
    return n, [due_groups(nodes, activations, p) for p in range(n)]


def due_groups(nodes: Sequence[Node], activations: Sequence[Activate], k: int) -> tuple[Group, ...]:
    """The nodes due at tick k in groups of equal ``offset_ns``, by offset; each group in run order."""
    due = [(n, a) for n, a in zip(nodes, activations) if (k - n.phase_ticks) % n.every == 0]
    return tuple((o, tuple(d for d in due if d[0].offset_ns == o)) for o in sorted({n.offset_ns for n, _ in due}))


@mypyc_attr(allow_interpreted_subclasses=True)  # RealtimeRun, and runs a test instruments
class Run:
    """A transport's ECUs stepped tick by tick for a duration; the history and timing of the last run."""

    def __init__(self, transport: Transport, save_interval: int | None = 1) -> None:
        """``save_interval``: ticks between history snapshots; None records no history."""
        self.transport = transport
        self.history = History(save_interval or 1)
        self.tick_listeners: list[TickListener] = [] if save_interval is None else [
            HistoryRecorder(self.history, transport.nodes)]
        self._reports: list[tuple[str, Callable[[], dict]]] = []
        self.wall_s = 0.0
        self.duration_s = 0.0

    @property
    def tick_ns(self) -> int:
        return self.transport.tick_ns

    def add_listener(self, listener: can.Listener | FrameListener, report: str | None = None) -> None:
        """Give every frame the transport carries, in order, to ``listener`` (a log writer, a python-can
        ``Listener``); with ``report``, its ``report()`` joins the timing block under that key. A listener
        whose ``on_frame`` is not None takes ``on_frame(timestamp_s, frame_id, is_extended_id, data)``
        instead where the transport offers it (lockstep: no ``can.Message`` is made for it)."""
        on_frame = getattr(listener, "on_frame", None)  # takes the frame's fields (a log writer)
        add_frame = getattr(self.transport, "add_frame_listener", None)  # a lockstep channel, no can.Message
        if on_frame is not None and add_frame is not None:
            add_frame(on_frame)
        else:
            self.transport.add_listener(listener.on_message_received if isinstance(listener, can.Listener)
                                        else listener)
        if report is not None:
            self._reports.append((report, listener.report))  # type: ignore[union-attr]

    def run(self, duration_s: float, progress: Progress | None = None, t0_ns: int | None = None,
            until: Callable[[], bool] | None = None) -> History:
        """Run ticks 0..N covering ``[0, duration_s]``; returns the history. Tick 0 is at ``t0_ns`` on the
        transport's wall clock (default: now); ``until()``, asked every ``UNTIL_EVERY_S``, ends the run
        early when it returns True."""
        transport = self.transport
        clock = transport.wall_clock
        self.duration_s = duration_s
        n_ticks = to_ns(duration_s) // transport.tick_ns + 1
        t0 = clock.now_ns() if t0_ns is None else t0_ns
        try:
            transport.start(t0)
            self._ticks(n_ticks, to_ns(duration_s), progress, until)
            transport.finish(n_ticks)
            self.wall_s = (clock.now_ns() - t0) / 1e9
        finally:
            transport.stop()
        return self.history

    def _ticks(self, n_ticks: int, end_ns: int, progress: Progress | None,
               until: Callable[[], bool] | None) -> None:
        """The tick loop; no activation after ``end_ns``, so a run covers the same instants on any tick."""
        transport = self.transport
        tick = transport.tick_ns
        nodes = transport.nodes
        activations = [transport.activation(n) for n in nodes]
        n_phases, phases = due_phases(nodes, activations)
        begin, end, bus_errors = transport.begin_tick, transport.end_tick, transport.bus_errors
        begin_phase = transport.begin_phase
        listeners = self.tick_listeners
        report_every = max(1, n_ticks // PROGRESS_STEPS)
        until_every = max(1, to_ns(UNTIL_EVERY_S) // tick)
        for k in range(n_ticks):
            begin(k)
            base = k * tick
            groups: Sequence[Group] = phases[k % n_phases] if phases is not None else due_groups(nodes, activations, k)
            if groups and base + groups[-1][0] > end_ns:  # the last tick: only up to the run's end
                groups = [g for g in groups if base + g[0] <= end_ns]
            for offset, due in groups:
                if offset:
                    begin_phase(base + offset)
                t_s = (base + offset) / 1e9
                for node, activate in due:
                    try:
                        activate(k, t_s)
                    except bus_errors as exc:
                        raise HilError(f"t={t_s:.3f} s, node {node.node}: bus failed: {exc}") from None
                    except Exception as exc:
                        raise StepError(t_s, node.node, f"{type(exc).__name__}: {exc}") from exc
            if end is not None:
                end()
            t_s = base / 1e9
            for listener in listeners:
                listener(k, t_s)
            if progress is not None and k % report_every == 0:
                progress(t_s)
            if until is not None and k % until_every == 0 and until():
                self.duration_s = t_s
                break

    def timing(self) -> dict:
        """Frame counts and speed of the last run (the ``timing`` block of the results)."""
        reports = {key: report() for key, report in self._reports}
        return self.transport.timing(self.duration_s, self.wall_s, reports)

    def close(self) -> None:
        self.transport.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

