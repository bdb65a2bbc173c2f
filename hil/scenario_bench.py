"""The scenario bench: one vehicle driven by a cycle or a pedal script, run once, then queried.

:class:`HilBench` is what the pytest fixture ``bench`` hands a test (``hil.pytest_plugin``): the run
happens at the first question asked of it, and every answer is read from the frames the run's bus
carried (:class:`FrameLog`), stamped in run time. It needs no pytest; docs/pytest.md documents it.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Mapping, Sequence

import can
import numpy as np

from hil.cycles import Cycle, load_cycle, truncate
from hil.faults import FaultInjector, FaultSpec, check_fault_times
from hil.frame_check import READABLE, MessageCheck
from hil.network import Network
from hil.results import RunResult
from hil.runtime.runner import run_lockstep, run_realtime
from hil.vehicles import load_vehicle

#: scripted pedal runs take this cycle's name (the gearbox's shift schedule)
PEDAL_CYCLE_NAME = "udds"


class PedalScript:
    """A scripted DRIVER: pedal positions linear between ``(t_s, accel_pct, brake_pct)`` points
    (two points at the same time make a step), held after the last one."""

    node = "DRIVER"
    period_s = 0.01
    tx = {"DRIVER_Pedals": ("AccelPedalPos", "BrakePedalPos", "PedalValid")}
    rx: Mapping[str, tuple[str, ...]] = {}

    def __init__(self, points: Sequence[tuple[float, float, float]]) -> None:
        if not points or any(b[0] < a[0] for a, b in zip(points, points[1:])):
            raise ValueError("pedals: expected (t_s, accel_pct, brake_pct) points in time order")
        self.t = [float(p[0]) for p in points]
        self.app = [float(p[1]) for p in points]
        self.bpp = [float(p[2]) for p in points]
        self._out = {"DRIVER_Pedals": {"PedalValid": 1}}

    def at(self, t_s: float) -> tuple[float, float]:
        """``(accel_pct, brake_pct)`` at ``t_s`` (s): the first point's before it, the last one's after."""
        i = bisect.bisect_right(self.t, t_s) - 1
        if i < 0:
            return self.app[0], self.bpp[0]
        if i >= len(self.t) - 1:
            return self.app[-1], self.bpp[-1]
        f = (t_s - self.t[i]) / (self.t[i + 1] - self.t[i])
        return (self.app[i] + f * (self.app[i + 1] - self.app[i]), self.bpp[i] + f * (self.bpp[i + 1] - self.bpp[i]))

    def step(self, t_s: float, rx) -> dict:
        """The ECU step: ``DRIVER_Pedals`` with the pedals at ``t_s`` (``PedalValid`` = 1)."""
        pedals = self._out["DRIVER_Pedals"]
        pedals["AccelPedalPos"], pedals["BrakePedalPos"] = self.at(t_s)
        return self._out


class FrameLog:
    """Every frame of a run by identifier, decoded on demand (``bench.log``).

    ``times[frame_id]`` (run time, s) and ``data[frame_id]`` (bytes) list every frame the bus carried,
    good or bad, DBC message or not; filled by the run (a bus listener), empty before it."""

    def __init__(self, network: Network) -> None:
        self.network = network
        self.times: dict[int, list[float]] = {}
        self.data: dict[int, list[bytes]] = {}
        self._decoded: dict[str, tuple[list[float], list[dict]]] = {}

    def __call__(self, msg: can.Message) -> None:
        """The bus listener: note ``msg`` (its timestamp in run time); error and remote frames are no
        message's."""
        if msg.is_error_frame or msg.is_remote_frame:
            return
        fid = msg.arbitration_id
        if fid not in self.times:
            self.times[fid], self.data[fid] = [], []
        self.times[fid].append(msg.timestamp)
        self.data[fid].append(bytes(msg.data))

    def decoded(self, name: str) -> tuple[list[float], list[dict]]:
        """``(times, values)`` of the frames of ``name`` whose CRC and length check: the data signals'
        physical values, without alive counter and CRC (a repeated counter still counts: its values are
        intact). Does not run the bench (read it after)."""
        if name not in self._decoded:
            msg = self.network.message(name)
            check = MessageCheck(msg).check
            times, values = [], []
            for t, data in zip(self.times.get(msg.frame_id, ()), self.data.get(msg.frame_id, ())):
                out: dict[str, float] = {}
                if check(data, out) >= READABLE:
                    times.append(t)
                    values.append(out)
            self._decoded[name] = times, values
        return self._decoded[name]

    def instants(self) -> list[float]:
        """Every distinct time (s) a frame was sent, sorted."""
        return sorted({t for ts in self.times.values() for t in ts})


class HilBench:
    """The ``bench`` fixture: one vehicle, a cycle or a pedal script, the faults; run once, then queried.

    ``realtime`` is ``(interface, channel)`` for a wall-clock run over python-can (``--hil-realtime``),
    None for lockstep; ``t_s`` is the cursor (s) of :meth:`signal` and ``can_bus.expect``; ``log`` the
    run's :class:`FrameLog`; ``injector_specs`` the faults added so far."""

    def __init__(self, network: Network, realtime: tuple[str, str] | None = None) -> None:
        self.network = network
        self.realtime = realtime
        self.injector_specs: list[FaultSpec] = []
        self._frames_to_send: list[tuple[float, can.Message]] = []
        self._config: dict | None = None
        self._result: RunResult | None = None
        self.log = FrameLog(network)
        self.t_s = 0.0

    def load(self, vehicle: str, *, cycle: str | Cycle | None = None,
             pedals: Sequence[tuple[float, float, float]] | None = None, duration_s: float | None = None,
             overrides: Mapping[str, object] | None = None) -> HilBench:
        """Choose the vehicle (``--set``-style ``overrides``) and what drives it: a cycle (a name, a CSV
        path or a :class:`Cycle`, with its own driver) or ``pedals`` (``(t_s, accel_pct, brake_pct)``
        points, a :class:`PedalScript`, run to its last point); ``duration_s`` (s) cuts the run. Returns
        the bench. ``ValueError`` unless exactly one of ``cycle`` and ``pedals``; ``RuntimeError`` after
        the run. A bad vehicle, cycle or override raises :class:`hil.errors.HilError` at the run."""
        self._before_the_run("load")
        if (cycle is None) == (pedals is None):
            raise ValueError("bench.load: give a cycle or pedals")
        self._config = {"vehicle": vehicle, "cycle": cycle, "pedals": pedals, "duration_s": duration_s,
                        "overrides": dict(overrides or {})}
        return self

    def _before_the_run(self, what: str) -> None:
        """``RuntimeError`` once the bench has run: what is added then would not be part of the run."""
        if self._result is not None:
            raise RuntimeError(f"the bench has run already: {what} before asking it anything")

    def _cycle(self) -> tuple[Cycle, list]:
        c = self._config
        if c["pedals"] is not None:
            script = PedalScript(c["pedals"])
            end = c["duration_s"] if c["duration_s"] is not None else script.t[-1]
            t = np.array([0.0, max(end, 0.01)])
            return Cycle(PEDAL_CYCLE_NAME, t, np.zeros(2), np.zeros(2)), [script]
        cycle = c["cycle"] if isinstance(c["cycle"], Cycle) else load_cycle(c["cycle"])
        if c["duration_s"] is not None:
            cycle = truncate(cycle, c["duration_s"])
        return cycle, []

    def run(self) -> RunResult:
        """Run now (once; later calls return the same result); later questions read this run.

        ``RuntimeError`` before :meth:`load`; :class:`hil.faults.FaultSpecError` for a fault starting at
        or after the run's end and ``ValueError`` for a frame sent after it (neither could happen);
        :class:`hil.errors.HilError` for a bad vehicle, cycle or override."""
        if self._result is not None:
            return self._result
        if self._config is None:
            raise RuntimeError("bench.load(vehicle, cycle=... or pedals=...) first")
        vehicle = load_vehicle(self._config["vehicle"], self._config["overrides"])
        cycle, substitute = self._cycle()
        check_fault_times(self.injector_specs, cycle.duration_s)
        for t_s, msg in self._frames_to_send:
            if t_s > cycle.duration_s + 1e-9:
                raise ValueError(f"can_bus.send: {self.network.by_id[msg.arbitration_id].name} at {t_s:g} s: "
                                 f"the run ends at {cycle.duration_s:g} s")
        injector = FaultInjector(self.network, self.injector_specs)
        for t_s, msg in self._frames_to_send:
            injector.schedule_frame(t_s, msg)
        scripted = bool(substitute)
        kwargs = dict(faults=injector, listeners=[self.log], substitute=substitute, metrics=not scripted)
        if self.realtime is None:
            self._result = run_lockstep(vehicle, cycle, self.network, **kwargs)
        else:
            self._result = run_realtime(vehicle, cycle, self.network, *self.realtime, **kwargs)
        return self._result

    @property
    def result(self) -> RunResult:
        """The run's :class:`RunResult` (mode, metrics, timing, history, faults), running it if need be."""
        return self.run()

    def _lookup(self, name: str) -> tuple[str, str]:
        message, _, signal = name.partition(".")
        if signal not in self.network.message(message).signals:
            raise KeyError(f"{name!r}: expected Message.Signal of the DBC")
        return message, signal

    def signal(self, name: str, at_s: float | None = None):
        """``"Message.Signal"`` in the last good frame sent at or before ``at_s`` (s; default: the cursor
        ``t_s``); its DBC start value before the first (as an ECU sees it). A physical value (int where
        the DBC scale and offset are integers). Runs the bench. ``KeyError`` for a signal not in the
        message, :class:`hil.errors.DbcError` for an unknown message."""
        message, signal = self._lookup(name)
        self.run()
        times, values = self.log.decoded(message)
        i = bisect.bisect_right(times, self.t_s if at_s is None else at_s) - 1
        return values[i][signal] if i >= 0 else self.network.message(message).start_values[signal]

    def series(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Every good frame's ``(times, values)`` of ``"Message.Signal"`` as arrays (s, physical values).
        Runs the bench; errors as :meth:`signal`."""
        message, signal = self._lookup(name)
        self.run()
        times, values = self.log.decoded(message)
        return np.asarray(times), np.asarray([v[signal] for v in values])

    def run_until(self, condition: Callable[[], bool], timeout_s: float) -> float:
        """Move the cursor frame instant by frame instant (from the cursor itself) until ``condition()``
        holds; returns that time (s), the cursor left there. Fails the test (``AssertionError``) if it does
        not hold within ``timeout_s`` (s) of the cursor, leaving the cursor at that timeout or the run's
        last frame. Runs the bench."""
        self.run()
        start = self.t_s
        instants = self.log.instants()
        for t in instants[bisect.bisect_left(instants, start):]:
            if t > start + timeout_s + 1e-9:
                break
            self.t_s = t
            if condition():
                return t
        self.t_s = min(start + timeout_s, instants[-1] if instants else start)
        raise AssertionError(f"condition not met within {timeout_s:g} s of t={start:g} s")

    def advance(self, t_s: float) -> HilBench:
        """Put the cursor at ``t_s`` (s); returns the bench. Runs nothing."""
        self.t_s = t_s
        return self
