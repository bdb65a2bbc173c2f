"""hil.runtime.lockstep.LockstepRun: ECUs on a drift-free grid at their DBC phases (HVSC 0 ms, DRIVER
8 ms); a frame reaches every node activated strictly after its sender."""

from __future__ import annotations

import can
import pytest

from hil.errors import StepError
from hil.runtime.lockstep import LockstepRun


def _tick(t_s):
    """The 10 ms tick an activation at ``t_s`` belongs to (DRIVER runs 8 ms into it)."""
    return int(t_s * 100 + 1e-6)


class Driver:
    """Puts the tick number on the bus (AccelPedalPos) and records what HVSC last said."""

    node = "DRIVER"
    period_s = 0.01
    tx = {"DRIVER_Pedals": ("AccelPedalPos",), "DRIVER_Status": ("TargetSpeed",)}
    rx = {"HVSC_Status": ("DiagCode",), "HVSC_MotorCmd": ("MotorTorqueReq",)}

    def __init__(self):
        self.seen = []

    def step(self, t_s, rx):
        k = _tick(t_s)
        self.seen.append((k, rx["HVSC_MotorCmd"]["MotorTorqueReq"], rx["HVSC_Status"]["DiagCode"]))
        return {"DRIVER_Pedals": {"AccelPedalPos": float(k)}, "DRIVER_Status": {"TargetSpeed": float(k)}}

    def snapshot(self):
        return {"k": float(len(self.seen))}


class Hvsc:
    """Echoes the tick number it is at (MotorTorqueReq, DiagCode) and records the pedal it sees."""

    node = "HVSC"
    period_s = 0.01
    tx = {"HVSC_MotorCmd": ("MotorTorqueReq",), "HVSC_Status": ("DiagCode",)}
    rx = {"DRIVER_Pedals": ("AccelPedalPos",)}

    def __init__(self, fail_at_s=None):
        self.seen = []
        self.fail_at_s = fail_at_s

    def step(self, t_s, rx):
        if self.fail_at_s is not None and t_s >= self.fail_at_s:
            raise RuntimeError("strategy diverged")
        k = _tick(t_s)
        self.seen.append((k, rx["DRIVER_Pedals"]["AccelPedalPos"]))
        return {"HVSC_MotorCmd": {"MotorTorqueReq": float(k)}, "HVSC_Status": {"DiagCode": k}}


def _run(network, duration_s=0.5, **hvsc_kw):
    driver, hvsc = Driver(), Hvsc(**hvsc_kw)
    run = LockstepRun(network, [driver, hvsc])
    frames = []
    run.add_listener(frames.append)
    try:
        history = run.run(duration_s)
    finally:
        run.close()
    return run, driver, hvsc, frames, history


def test_tick_is_10_ms(network):
    run = LockstepRun(network, [Driver(), Hvsc()])
    try:
        assert run.tick_ns == 10_000_000
        assert len(run.hosts) == 2
    finally:
        run.close()


def test_a_frame_reaches_the_nodes_activated_strictly_later(network):
    _, driver, hvsc, _, _ = _run(network)
    assert [k for k, _ in hvsc.seen] == list(range(51))
    assert [k for k, _, _ in driver.seen] == list(range(50))  # no activation after the run's 0.5 s
    # HVSC (0 ms) comes before DRIVER (8 ms) in a tick: it sees DRIVER's frame of the previous tick
    assert hvsc.seen[0] == (0, 0.0)
    assert all(pedal == pytest.approx(k - 1) for k, pedal in hvsc.seen[1:])
    # and DRIVER sees HVSC's 10 ms command of the same tick, sent 8 ms before
    assert all(torque == pytest.approx(k) for k, torque, _ in driver.seen)


def test_100_ms_status_is_seen_8_ms_after_it_was_sent(network):
    _, driver, _, _, _ = _run(network)
    for k, _, diag in driver.seen:
        assert diag == (k // 10) * 10, k


def test_message_periods(network):
    _, _, _, frames, _ = _run(network)
    by_name = {}
    for m in frames:
        name = network.by_id[m.arbitration_id].name
        by_name.setdefault(name, []).append(round(m.timestamp * 1000))
    assert by_name["DRIVER_Pedals"] == list(range(8, 499, 10))
    assert by_name["HVSC_MotorCmd"] == list(range(0, 501, 10))
    assert by_name["DRIVER_Status"] == list(range(8, 409, 100))
    assert by_name["HVSC_Status"] == list(range(0, 501, 100))


def test_counters_advance_per_frame_and_nothing_is_rejected(network):
    run, _, _, frames, _ = _run(network)
    status = network.message("DRIVER_Status")
    counters = [status.codec.decode(bytes(m.data), {}) for m in frames if m.arbitration_id == status.frame_id]
    assert counters == list(range(5))  # DRIVER_Status at 8, 108, ... 408 ms
    timing = run.timing()
    assert timing["frames"] == len(frames) == 51 + 50 + 6 + 5  # HVSC's and DRIVER's
    assert timing["frames_rejected"] == 0 and timing["counter_gaps"] == 0
    assert timing["tick_ms"] == 10.0
    assert all(h.stats.rejected == 0 for h in run.hosts)
    hvsc_host = next(h for h in run.hosts if h.node == "HVSC")
    assert hvsc_host.stats.accepted == 50  # every pedal frame (the last, at 498 ms, read at 500 ms)


def test_frames_are_tapped_in_time_order(network):
    _, _, _, frames, _ = _run(network)
    stamps = [m.timestamp for m in frames]
    assert stamps == sorted(stamps)


def test_python_can_listener(network):
    run = LockstepRun(network, [Driver(), Hvsc()])
    reader = can.BufferedReader()
    run.add_listener(reader)
    try:
        run.run(0.02)
    finally:
        run.close()
    got = []
    while (m := reader.get_message(0)) is not None:
        got.append(m.arbitration_id)
    pedals, cmd = network.message("DRIVER_Pedals").frame_id, network.message("HVSC_MotorCmd").frame_id
    status = network.message("DRIVER_Status").frame_id, network.message("HVSC_Status").frame_id
    assert got == [cmd, status[1], pedals, status[0], cmd, pedals, cmd]  # no DRIVER after 20 ms


def test_run_is_deterministic(network):
    first = [(m.arbitration_id, m.timestamp, bytes(m.data)) for m in _run(network, 0.3)[3]]
    second = [(m.arbitration_id, m.timestamp, bytes(m.data)) for m in _run(network, 0.3)[3]]
    assert first == second and len(first) > 0


def test_history_records_snapshots(network):
    _, _, _, _, history = _run(network, 0.1)
    cols = history.arrays()
    assert list(cols["t_s"]) == pytest.approx([k / 100 for k in range(11)])
    # DRIVER's activations so far; the last tick's, 8 ms after the run's end, does not happen
    assert list(cols["DRIVER.k"]) == [float(k + 1) for k in range(10)] + [10.0]
    assert "HVSC.k" not in cols  # Hvsc has no snapshot()


def test_step_error_names_node_and_time(network):
    run = LockstepRun(network, [Driver(), Hvsc(fail_at_s=0.03)])
    try:
        with pytest.raises(StepError) as info:
            run.run(0.1)
    finally:
        run.close()
    err = info.value
    assert err.node == "HVSC"
    assert err.t_s == pytest.approx(0.03)
    assert isinstance(err.__cause__, RuntimeError)
    assert "HVSC" in str(err) and "t=0.030 s" in str(err) and "strategy diverged" in str(err)


def test_close_shuts_every_bus(network):
    run = LockstepRun(network, [Driver(), Hvsc()])
    run.close()
    assert all(h.bus._is_shutdown for h in run.hosts)


# --- configuration errors ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def timing_network(fixtures_dir):
    from hil.network import Network

    return Network.from_file(fixtures_dir / "no_cycle_time.dbc")


class _Sender:
    node = "SENDER"
    rx = {}

    def __init__(self, message, period_s=0.01):
        self.tx = {message: ()}
        self.period_s = period_s

    def step(self, t_s, rx):
        return {}


def test_unknown_node_is_a_dbc_error(network):
    from hil.errors import DbcError

    class Ghost(Driver):
        node = "GHOST"

    with pytest.raises(DbcError, match="GHOST"):
        LockstepRun(network, [Ghost()])


def test_tx_message_without_cycle_time_is_a_dbc_error(timing_network):
    from hil.errors import DbcError

    with pytest.raises(DbcError, match="no GenMsgCycleTime"):
        LockstepRun(timing_network, [_Sender("Untimed_Msg")])


def test_message_faster_than_its_ecu_keeps_its_dbc_cycle(timing_network):
    from hil.errors import HilError

    try:
        run = LockstepRun(timing_network, [_Sender("Timed_Msg", period_s=0.02)])
    except HilError:
        return  # refusing the configuration is fine too
    frames = []
    run.add_listener(frames.append)
    try:
        run.run(0.1)
    finally:
        run.close()
    assert [round(m.timestamp * 1000) for m in frames] == list(range(0, 101, 10))
