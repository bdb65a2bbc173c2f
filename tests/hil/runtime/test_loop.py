"""hil.runtime.loop: the one tick loop, over a transport that only writes down what it is asked."""

from __future__ import annotations

import pytest

from hil.runtime.clock import WallClock
from hil.errors import HilError, StepError
from hil.runtime.loop import MAX_PHASES, Run, due_phases

TICK_NS = 10_000_000


class _Ecu:
    def __init__(self, node, every, fail_at=None, snapshot=True, phase_ticks=0, offset_ns=0):
        self.node, self.every, self.fail_at = node, every, fail_at
        self.phase_ticks, self.offset_ns = phase_ticks, offset_ns
        if snapshot:
            self.snapshot = lambda: {"every": float(every)}


class _Node:
    def __init__(self, ecu):
        self.ecu, self.node, self.every = ecu, ecu.node, ecu.every
        self.phase_ticks, self.offset_ns = ecu.phase_ticks, ecu.offset_ns


class _Transport:
    """Records the loop's calls; ``raise_at`` makes an activation raise ``error``."""

    tick_ns = TICK_NS
    bus_errors = (ConnectionError,)

    def __init__(self, *ecus, end_tick=True):
        self.nodes = [_Node(e) for e in ecus]
        self.wall_clock = WallClock()
        self.calls: list = []
        self.end_tick = (lambda: self.calls.append("end")) if end_tick else None
        self.listeners = []

    def activation(self, node):
        def activate(k, t_s):
            if node.ecu.fail_at is not None and k == node.ecu.fail_at[0]:
                raise node.ecu.fail_at[1]
            self.calls.append((node.node, k, t_s))
        return activate

    def start(self, t0_ns):
        self.calls.append("start")

    def stop(self):
        self.calls.append("stop")

    def begin_tick(self, k):
        self.calls.append(("begin", k))

    def begin_phase(self, t_ns):
        self.calls.append(("phase", t_ns))

    def finish(self, n_ticks):
        self.calls.append(("finish", n_ticks))

    def add_listener(self, listener):
        self.listeners.append(listener)

    def timing(self, duration_s, wall_s, reports):
        return {"duration_s": duration_s, **reports}

    def close(self):
        self.calls.append("close")


def test_ticks_activate_due_nodes_in_order_between_begin_and_end():
    t = _Transport(_Ecu("A", 1), _Ecu("B", 2))
    with Run(t) as run:
        run.run(0.02)
    assert t.calls == ["start", ("begin", 0), ("A", 0, 0.0), ("B", 0, 0.0), "end",
                       ("begin", 1), ("A", 1, 0.01), "end",
                       ("begin", 2), ("A", 2, 0.02), ("B", 2, 0.02), "end", ("finish", 3), "stop", "close"]


def test_history_progress_and_timing_reports():
    t = _Transport(_Ecu("A", 1), _Ecu("B", 1, snapshot=False), end_tick=False)
    seen = []

    class Meter:
        def __call__(self, msg):
            pass

        def report(self):
            return {"n": 1}

    run = Run(t, save_interval=2)
    run.add_listener(Meter(), report="meter")
    history = run.run(0.04, progress=seen.append)
    cols = history.arrays()
    assert list(cols["t_s"]) == pytest.approx([0.0, 0.02, 0.04]) and list(cols["A.every"]) == [1.0] * 3
    assert "B.every" not in cols and seen == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04])
    assert run.timing() == {"duration_s": 0.04, "meter": {"n": 1}} and len(t.listeners) == 1


def test_until_ends_the_run_early():
    t = _Transport(_Ecu("A", 1))
    run = Run(t)
    run.run(10.0, until=lambda: True)
    assert run.duration_s == 0.0 and ("begin", 1) not in t.calls and t.calls[-1] == "stop"


def test_an_ecu_error_is_a_step_error_a_bus_error_a_hil_error_and_the_transport_stops():
    t = _Transport(_Ecu("A", 1, fail_at=(3, RuntimeError("diverged"))))
    with pytest.raises(StepError, match="diverged") as info:
        Run(t).run(0.1)
    assert info.value.node == "A" and info.value.t_s == pytest.approx(0.03) and t.calls[-1] == "stop"
    t = _Transport(_Ecu("A", 1, fail_at=(2, ConnectionError("gone"))))
    with pytest.raises(HilError, match="t=0.020 s, node A: bus failed: gone"):
        Run(t).run(0.1)


def test_due_phases_tabulate_the_pattern_or_give_up():
    nodes = [_Node(_Ecu("A", 2)), _Node(_Ecu("B", 3))]
    n, phases = due_phases(nodes, ["a", "b"])
    assert n == 6 and [[a for _, g in p for _, a in g] for p in phases] == [
        ["a", "b"], [], ["a"], ["b"], ["a"], []]
    n, phases = due_phases([_Node(_Ecu("A", MAX_PHASES + 1))], ["a"])
    assert phases is None


def test_phased_nodes_run_in_offset_groups_after_begin_phase_at_their_instant():
    t = _Transport(_Ecu("C", 1, offset_ns=4_000_000), _Ecu("A", 1), _Ecu("B", 2, phase_ticks=1, offset_ns=2_000_000),
                   _Ecu("D", 1, offset_ns=2_000_000), end_tick=False)
    history = Run(t).run(0.015)
    assert t.calls == ["start", ("begin", 0), ("A", 0, 0.0), ("phase", 2_000_000), ("D", 0, 0.002),
                       ("phase", 4_000_000), ("C", 0, 0.004),
                       ("begin", 1), ("A", 1, 0.01), ("phase", 12_000_000), ("B", 1, 0.012), ("D", 1, 0.012),
                       ("phase", 14_000_000), ("C", 1, 0.014), ("finish", 2), "stop"]
    assert list(history.arrays()["t_s"]) == pytest.approx([0.0, 0.01])


def test_no_activation_after_the_end_of_the_run():
    t = _Transport(_Ecu("A", 1), _Ecu("D", 1, offset_ns=2_000_000), end_tick=False)
    Run(t).run(0.011)
    assert [c for c in t.calls if isinstance(c, tuple) and c[0] in "AD"] == [
        ("A", 0, 0.0), ("D", 0, 0.002), ("A", 1, 0.01)]


def test_a_slow_pattern_filters_each_tick():
    t = _Transport(_Ecu("A", 1), _Ecu("B", MAX_PHASES + 1))
    Run(t).run(0.02)
    assert [c for c in t.calls if isinstance(c, tuple) and c[0] in "AB"] == [
        ("A", 0, 0.0), ("B", 0, 0.0), ("A", 1, 0.01), ("A", 2, 0.02)]


def test_the_send_schedule_keeps_the_latest_values_and_gives_the_due_slots(network):
    from hil.ecu import TxSchedule

    class Driver:
        node, period_s, rx = "DRIVER", 0.01, {}
        tx = {"DRIVER_Pedals": ("AccelPedalPos",), "DRIVER_Status": ("TargetSpeed",)}

    tx = TxSchedule(Driver(), network, TICK_NS)
    assert [s.name for s in tx.due({"DRIVER_Status": {"TargetSpeed": 1.0}}, 0)] == ["DRIVER_Pedals", "DRIVER_Status"]
    assert [s.name for s in tx.due({"DRIVER_Status": {"TargetSpeed": 2.0}}, 1)] == ["DRIVER_Pedals"]
    status = tx.due({}, 10)[1]
    assert status.name == "DRIVER_Status" and status.values == {"TargetSpeed": 2.0} and tx.slots[0].values == {}


def test_without_save_interval_the_run_records_no_history():
    t = _Transport(_Ecu("A", 1))
    run = Run(t, save_interval=None)
    assert run.tick_listeners == [] and run.run(0.02).arrays()["t_s"].size == 0
    assert ("A", 2, 0.02) in t.calls
