"""The bench as pytest fixtures: scenario tests against the controller, in lockstep or real time.

Registered under the entry point ``pytest11`` (``hil``), so any test in an
environment with powertrain-hil installed gets the fixtures ``bench``,
``can_bus`` and ``faults`` (and the session's ``hil_network``); docs/pytest.md
documents every one, with examples that run as tests::

    def test_ecm_timeout_reaches_the_safe_state(bench, can_bus, faults):
        bench.load("conv-100kw", pedals=[(0, 30, 0), (3, 30, 0)])    # 30 % accelerator for 3 s
        faults.add("drop:ECM_Status@1s+0.5s")
        [fault] = faults.report                                       # runs the bench
        assert fault["detected_ms"] <= 30 and fault["state"] == "SafeState"
        bench.run_until(lambda: bench.signal("HVSC_Status.HvscState") == 3, timeout_s=1.5)
        assert bench.signal("HVSC_EngineCmd.EngineTorqueReq") == 0    # the engine idles
        can_bus.expect("HVSC_Status", after_s=1.5, within_ms=400, HvscState=1)   # Ready again

A run happens once, at the first question asked of it (``run_until``,
``signal``, ``can_bus.expect``, ``faults.report``...); everything is then read
from the frames recorded on the bus, stamped in run time (a frame's time is
when it was sent). Faults and frames are added before that run (after it they
raise ``RuntimeError``). ``--hil-realtime --hil-bus udp_multicast|socketcan
[--hil-channel CH]`` runs the same tests paced by the wall clock over that bus (udp_multicast only
inside a private network namespace:
``unshare -n sh -c 'ip link set lo up; ip route add 224.0.0.0/4 dev lo; pytest ...'``).
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import can
import numpy as np
import pytest

from hil.cycles import Cycle, load_cycle, truncate
from hil.e2e import NEXT_COUNTER
from hil.faults import FaultInjector, FaultSpec, check_fault_times, load_scenario, parse_fault
from hil.frame_check import READABLE, MessageCheck
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.results import RunResult
from hil.runtime.runner import run_lockstep, run_realtime
from hil.vehicles import load_vehicle

REALTIME_CHANNELS = {"socketcan": "vcan0", "udp_multicast": "239.74.163.2"}
#: scripted pedal runs take this cycle's name (the gearbox's shift schedule)
PEDAL_CYCLE_NAME = "udds"


def pytest_addoption(parser) -> None:
    group = parser.getgroup("hil", "powertrain-hil bench")
    group.addoption("--hil-realtime", action="store_true",
                    help="run the bench fixtures in real time (wall clock) over --hil-bus instead of lockstep")
    group.addoption("--hil-bus", default="udp_multicast", choices=sorted(REALTIME_CHANNELS),
                    help="python-can interface of --hil-realtime (udp_multicast: inside a private netns only)")
    group.addoption("--hil-channel", default=None, metavar="CH",
                    help="bus channel of --hil-realtime (default vcan0, or 239.74.163.2 for udp_multicast)")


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
        """The bus listener: note ``msg`` (its timestamp in run time)."""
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


class CanBusProbe:
    """The ``can_bus`` fixture: frames by DBC name and signal values, sent into and read from the bench's run."""

    def __init__(self, bench: HilBench) -> None:
        self.bench = bench
        self._counters: dict[str, int] = {}

    def send(self, name: str, at_s: float, counter: int | None = None, **values: float) -> None:
        """Put one ``name`` frame with ``values`` (physical; DBC start values for the rest, CRC set) on the
        bus at ``at_s`` (s), beside the traffic of the run: at the first activation at or after ``at_s`` of
        a node that is none of its receivers, before that node's frames. Its alive counter is ``counter`` (default: 0, 1, ... per message).
        Before the run only (``RuntimeError`` after); a frame after the run's end is a ``ValueError``
        when the bench runs; :class:`hil.errors.DbcError` for an unknown message."""
        self.bench._before_the_run("send")
        msg = self.bench.network.message(name)
        if counter is None:
            counter = self._counters.get(name, 0)
            self._counters[name] = NEXT_COUNTER[counter]
        data = msg.codec.encode({**msg.start_values, **values}, counter)
        self.bench._frames_to_send.append(
            (at_s, can.Message(arbitration_id=msg.frame_id, is_extended_id=msg.is_extended_id, data=data, check=False)))

    def frames(self, name: str) -> list[tuple[float, dict]]:
        """``(t_s, values)`` of every good frame of ``name``, in time order (values: the data signals'
        physical values). Runs the bench."""
        self.bench.run()
        return list(zip(*self.bench.log.decoded(name)))

    def expect(self, name: str, after_s: float | None = None, within_ms: float | None = None,
               **expected) -> tuple[float, dict]:
        """The first ``name`` frame sent at or after ``after_s`` (s; default: the cursor) whose signals
        match ``expected`` (a value, compared with ``pytest.approx``, or a predicate); with ``within_ms``
        (ms) it must come within that time of ``after_s``. Returns its ``(t_s, values)``; the cursor stays.
        ``AssertionError`` if there is none, ``KeyError`` for a keyword that is no signal of ``name``.
        Runs the bench."""
        self.bench.run()
        start = self.bench.t_s if after_s is None else after_s
        for t, values in self.frames(name):
            if t < start - 1e-9:
                continue
            if within_ms is not None and t > start + within_ms / 1e3 + 1e-9:
                break
            if all(v(values[k]) if callable(v) else values[k] == pytest.approx(v) for k, v in expected.items()):
                return t, values
        window = "" if within_ms is None else f" within {within_ms:g} ms"
        raise AssertionError(f"no {name} frame with {expected} from t={start:g} s{window}")

    def assert_cycle_time(self, name: str | None = None, tolerance: float = 0.1) -> dict[str, tuple[float, float]]:
        """Every interval between two frames of ``name`` (or of each cyclic message seen) is its DBC
        cycle time ± ``tolerance`` (a fraction: 0.1 = ±10 %); returns ``{message: (shortest, longest)
        interval in ms}``. ``AssertionError`` naming each message out of tolerance or with fewer than two
        frames. Runs the bench."""
        return assert_cycle_time(self.bench, name, tolerance)

    def assert_no_frame_rejected(self) -> None:
        """No receiver rejected a frame (CRC, length, repeated counter) and no alive counter skipped
        (``timing["frames_rejected"]``, ``["counter_gaps"]``); else ``AssertionError``. Runs the bench."""
        assert_no_frame_rejected(self.bench)


class FaultPlan:
    """The ``faults`` fixture: faults for the bench's run (specs, scenario files or helpers), and the report."""

    def __init__(self, bench: HilBench) -> None:
        self.bench = bench

    def add(self, spec: str) -> FaultSpec:
        """A spec ``KIND:TARGET@START[+DURATION][,key=value]`` (``hil.faults``), parsed and checked
        against the DBC at once (:class:`hil.faults.FaultSpecError`); returns it. Before the run only
        (``RuntimeError`` after); one starting at or after the run's end fails the run."""
        self.bench._before_the_run("add faults")
        fault = parse_fault(spec, self.bench.network)
        self.bench.injector_specs.append(fault)
        return fault

    def inject(self, kind: str, target: str, at_s: float, for_s: float | None = None, **options) -> FaultSpec:
        """The same as keywords, ``at_s`` and ``for_s`` in s:
        ``faults.inject("delay", "ECM_Status", 1.0, 0.5, by="50ms")``."""
        text = f"{kind}:{target}@{at_s!r}s" + ("" if for_s is None else f"+{for_s!r}s")
        return self.add(text + "".join(f",{k}={v}" for k, v in options.items()))

    def scenario(self, path: str | Path) -> list[FaultSpec]:
        """Every fault of a YAML scenario file (``faults:`` spec strings or ``{kind, target, at, for,
        ...options}`` mappings, as ``hil run --scenario``); returns them. ``FaultSpecError`` names the file."""
        self.bench._before_the_run("add faults")
        specs = load_scenario(path, self.bench.network)
        self.bench.injector_specs += specs
        return specs

    @property
    def report(self) -> list[dict]:
        """One entry per fault, in the order added (runs the bench): ``fault``, ``kind``, ``target``,
        ``start_s``, ``end_s``, ``frames_affected``, ``detected_ms``, ``diag_code``, ``state``,
        ``entered_ms``, ``diag_codes``, ``reported_ms``, ``recovered_s``, ``recovery_ms``,
        ``max_speed_error_kph`` (``hil.faults.observer``; ms from the fault's start unless named ``_s``)."""
        return self.bench.run().faults or []


def within_ms(t_s: float, reference_s: float, n_ms: float) -> bool:
    """``t_s`` comes at most ``n_ms`` after ``reference_s`` (and not before it)."""
    return reference_s - 1e-9 <= t_s <= reference_s + n_ms / 1e3 + 1e-9


def assert_within_ms(t_s: float | None, reference_s: float, n_ms: float, what: str = "event") -> None:
    """:func:`within_ms` as an assertion naming ``what``; ``t_s`` None (the event never came) fails too."""
    assert t_s is not None and within_ms(t_s, reference_s, n_ms), \
        f"{what} at {t_s} s, expected within {n_ms:g} ms of {reference_s:g} s"


def assert_cycle_time(bench: HilBench, name: str | None = None, tolerance: float = 0.1) -> dict:
    """:meth:`CanBusProbe.assert_cycle_time` for ``bench``."""
    bench.run()
    names = [name] if name else [m.name for m in bench.network.by_name.values()
                                 if m.cycle_time_ns and m.frame_id in bench.log.times]
    found, bad = {}, []
    for n in names:
        msg = bench.network.message(n)
        intervals = np.diff(bench.log.times.get(msg.frame_id, []))
        if intervals.size == 0:
            bad.append(f"{n}: fewer than two frames")
            continue
        nominal = msg.cycle_time_ns / 1e9
        lo, hi = float(intervals.min()), float(intervals.max())
        found[n] = (round(lo * 1e3, 3), round(hi * 1e3, 3))
        if lo < nominal * (1 - tolerance) or hi > nominal * (1 + tolerance):
            bad.append(f"{n}: intervals {lo * 1e3:.3f}..{hi * 1e3:.3f} ms, "
                       f"cycle {nominal * 1e3:g} ms ± {tolerance:.0%}")
    assert not bad, "; ".join(bad)
    return found


def assert_no_frame_rejected(bench: HilBench) -> None:
    """:meth:`CanBusProbe.assert_no_frame_rejected` for ``bench``."""
    timing = bench.run().timing
    rejected, gaps = timing.get("frames_rejected", 0), timing.get("counter_gaps", timing.get("frames_lost", 0))
    assert rejected == 0 and gaps == 0, f"{rejected} frame(s) rejected, {gaps} lost (counter gaps)"


@pytest.fixture(scope="session")
def hil_network() -> Network:
    """The project DBC, compiled once per session."""
    return Network.from_file(DBC_DEFAULT)


@pytest.fixture
def bench(request, hil_network) -> HilBench:
    """A bench for one run: ``bench.load(vehicle, cycle=... | pedals=[(t, accel %, brake %), ...])``;
    then ``bench.run_until(cond, timeout_s)``, ``bench.signal("MCU_Status.MotorSpeed")``,
    ``bench.series(...)``, ``bench.result`` (metrics, timing, faults). Lockstep unless ``--hil-realtime``;
    in real time a run with deadline misses no machine stall explains fails the test at teardown (the
    explained ones are reported in its "hil timing" section)."""
    config = request.config
    realtime = None
    if config.getoption("--hil-realtime"):
        interface = config.getoption("--hil-bus")
        realtime = (interface, config.getoption("--hil-channel") or REALTIME_CHANNELS[interface])
    hil_bench = HilBench(hil_network, realtime)
    yield hil_bench
    if realtime is not None and hil_bench._result is not None:
        verdict = realtime_verdict(hil_bench._result.timing)
        if verdict:
            request.node.add_report_section("teardown", "hil timing", verdict[1])
            if verdict[0]:
                pytest.fail(verdict[1], pytrace=False)


def realtime_verdict(timing: Mapping) -> tuple[bool, str] | None:
    """``(failed, text)`` for a real-time run's deadline misses (None without any): it fails on the
    unexplained ones; the explained ones are listed with their stalls."""
    misses = timing.get("deadline_misses", 0)
    if not misses:
        return None
    unexplained = timing.get("deadline_misses_unexplained", misses)
    lines = [f"{misses} deadline miss(es), {unexplained} unexplained (stall monitor: {timing.get('stall_monitor')})"]
    for e in timing.get("deadline_misses_explained", []):
        lines.append(f"  {e['misses']} miss(es) of {', '.join(e['nodes'])}, up to {e['late_max_ms']} ms late: "
                     f"stall of cpu{e['stall']['cpu']} at {e['stall']['t_s']} s, {e['stall']['ms']} ms")
    return unexplained > 0, "\n".join(lines)


@pytest.fixture
def can_bus(bench) -> CanBusProbe:
    """The bench's bus by DBC name: ``send(name, at_s, counter, **values)``, ``expect(name, after_s, within_ms,
    **values)``, ``frames(name)``, ``assert_cycle_time()``, ``assert_no_frame_rejected()``."""
    return CanBusProbe(bench)


@pytest.fixture
def faults(bench) -> FaultPlan:
    """Faults for the bench's run: ``add("drop:ECM_Status@1s+0.5s")``, ``inject(kind, target, at_s,
    for_s, **options)``, ``scenario(path)``; after it, ``report`` (detection, state, recovery per fault)."""
    return FaultPlan(bench)


__all__ = ["HilBench", "CanBusProbe", "FaultPlan", "PedalScript", "within_ms", "assert_within_ms",
           "assert_cycle_time", "assert_no_frame_rejected"]
