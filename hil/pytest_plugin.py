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

The bench itself, its run and its queries, is :mod:`hil.scenario_bench`; this module adds the
command-line options, the ``can_bus`` and ``faults`` probes, the assertion helpers and the fixtures.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import can
import numpy as np
import pytest

from hil.dut import DUT_FAILURE
from hil.e2e import NEXT_COUNTER
from hil.faults import FaultSpec, load_scenario, parse_fault
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.scenario_bench import HilBench, PedalScript  # re-exported: docs/pytest.md imports them from here

REALTIME_CHANNELS = {"socketcan": "vcan0", "udp_multicast": "239.74.163.2"}


def pytest_addoption(parser) -> None:
    group = parser.getgroup("hil", "powertrain-hil bench")
    group.addoption("--hil-realtime", action="store_true",
                    help="run the bench fixtures in real time (wall clock) over --hil-bus instead of lockstep")
    group.addoption("--hil-bus", default="udp_multicast", choices=sorted(REALTIME_CHANNELS),
                    help="python-can interface of --hil-realtime (udp_multicast: inside a private netns only)")
    group.addoption("--hil-channel", default=None, metavar="CH",
                    help="bus channel of --hil-realtime (default vcan0, or 239.74.163.2 for udp_multicast)")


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
    ``bench.series(...)``, ``bench.result`` (metrics, timing, faults, dut). Lockstep unless ``--hil-realtime``.
    A run whose DUT verdict failed (:mod:`hil.dut`: rejected frames, a plant reaction or a foreign sender no
    injected fault explains) fails the test at teardown, unless it is marked ``hil_dut_fails``; the
    session then exits 3 (:data:`hil.dut.DUT_FAILURE`) instead of 1. In real time deadline misses no
    machine stall explains fail it too (the explained ones are reported in its "hil timing" section)."""
    config = request.config
    realtime = None
    if config.getoption("--hil-realtime"):
        interface = config.getoption("--hil-bus")
        realtime = (interface, config.getoption("--hil-channel") or REALTIME_CHANNELS[interface])
    hil_bench = HilBench(hil_network, realtime)
    yield hil_bench
    result = hil_bench._result
    if result is None:
        return
    lines = dut_verdict(result.dut, request.node.get_closest_marker("hil_dut_fails") is not None)
    if lines:
        request.config.stash[DUT_FAILED] = True
    if realtime is not None:
        verdict = realtime_verdict(result.timing)
        if verdict:
            request.node.add_report_section("teardown", "hil timing", verdict[1])
            if verdict[0]:
                lines.append(verdict[1])
    if lines:
        pytest.fail("\n".join(lines), pytrace=False)


#: set in the session's stash once a test's DUT failed: the session then exits with DUT_FAILURE
DUT_FAILED = pytest.StashKey[bool]()


def pytest_configure(config) -> None:
    config.addinivalue_line("markers", "hil_dut_fails: the test expects the bench's DUT verdict to fail "
                                       "(a misbehaving DUT on purpose): the bench fixture then does not fail it")


def pytest_sessionfinish(session, exitstatus) -> None:
    """A session whose failures include a failed DUT verdict exits with :data:`hil.dut.DUT_FAILURE`."""
    if session.config.stash.get(DUT_FAILED, False) and exitstatus == pytest.ExitCode.TESTS_FAILED:
        session.exitstatus = DUT_FAILURE


def dut_verdict(dut: Mapping | None, expected: bool) -> list[str]:
    """The teardown failure's lines for a run whose DUT failed (:mod:`hil.dut`), none when it passed
    or the test is marked ``hil_dut_fails``."""
    if dut is None or not dut["failed"] or expected:
        return []
    return [f"the device under test failed: {f}" for f in dut["failures"]]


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
