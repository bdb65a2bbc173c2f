"""python-can's socketcan interface and our codec on a real kernel vcan0.

These tests need a Linux kernel with CAN (AF_CAN, can-raw, can-bcm) and an up
``vcan0``. Where the kernel has none (the development and CI machines), run
them inside the QEMU guest: ``tools/vcan-guest python -m pytest tests/socketcan
-q --color=no`` (``tests/test_vcan_guest.py`` does that). Elsewhere the whole
module is skipped with the reason.
"""

from __future__ import annotations

import socket
import statistics
import subprocess
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.guest  # a kernel vcan0: run in the QEMU guest (tests/test_vcan_guest.py)

CHANNEL = "vcan0"
ARPHRD_CAN = 280
IFF_UP = 0x1


def _why_no_vcan() -> str | None:
    if not hasattr(socket, "AF_CAN"):
        return "socket.AF_CAN is missing: this Python has no SocketCAN support"
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
    except OSError as exc:
        return (f"the kernel has no CAN_RAW sockets ({exc.strerror}); "
                "run these tests with tools/vcan-guest")
    net = Path("/sys/class/net") / CHANNEL
    try:
        kind = int((net / "type").read_text())
        flags = int((net / "flags").read_text(), 16)
    except (OSError, ValueError):
        return f"no {CHANNEL} interface (ip link add dev {CHANNEL} type vcan; ip link set {CHANNEL} up)"
    if kind != ARPHRD_CAN:
        return f"{CHANNEL} is not a CAN interface (link type {kind})"
    if not flags & IFF_UP:
        return f"{CHANNEL} is down (ip link set {CHANNEL} up)"
    return None


_reason = _why_no_vcan()
if _reason:
    pytest.skip(_reason, allow_module_level=True)

import can  # noqa: E402

from hil import paths  # noqa: E402
from hil.codec import CRC_MISMATCH  # noqa: E402
from hil.network import Network  # noqa: E402

RX_TIMEOUT = 2.0


def _ip(*args: str) -> str:
    done = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10)
    assert done.returncode == 0, f"ip {' '.join(args)}: {done.stderr.strip()}"
    return done.stdout


def _ensure_vcan0() -> None:
    if not (Path("/sys/class/net") / CHANNEL).exists():
        _ip("link", "add", "dev", CHANNEL, "type", "vcan")
    _ip("link", "set", CHANNEL, "up")


@pytest.fixture
def open_bus():
    """``open_bus(**kwargs)`` opens a socketcan bus on vcan0, shut down after the test."""
    _ensure_vcan0()
    buses = []

    def make(**kwargs):
        bus = can.Bus(interface="socketcan", channel=CHANNEL, **kwargs)
        buses.append(bus)
        return bus

    yield make
    for bus in buses:
        bus.shutdown()


def _recv_data(bus, timeout=RX_TIMEOUT):
    """The next frame that is not an error frame, or None."""
    deadline = time.monotonic() + timeout
    while (left := deadline - time.monotonic()) > 0:
        msg = bus.recv(timeout=left)
        if msg is None or not msg.is_error_frame:
            return msg
    return None


def test_vcan0_is_a_kernel_vcan_interface():
    out = _ip("-details", "link", "show", CHANNEL)
    print(f"\n$ ip -details link show {CHANNEL}\n{out.rstrip()}")
    assert f"{CHANNEL}:" in out
    assert "link/can" in out
    assert "vcan" in out.split("link/can", 1)[1]


@pytest.mark.parametrize(("arbitration_id", "extended"), [(0x123, False), (0x1ABCDE42, True)],
                         ids=["standard", "extended"])
def test_raw_frames_between_two_buses(open_bus, arbitration_id, extended):
    tx, rx = open_bus(), open_bus()
    sent = can.Message(arbitration_id=arbitration_id, is_extended_id=extended,
                       data=bytes([0xDE, 0xAD, 0xBE, 0xEF, 0, 1, 2, 3]))
    tx.send(sent)
    got = _recv_data(rx)
    assert got is not None, "the other bus received nothing"
    assert got.arbitration_id == arbitration_id
    assert got.is_extended_id is extended
    assert bytes(got.data) == bytes(sent.data) and got.dlc == 8
    assert got.channel == CHANNEL
    assert _recv_data(tx, timeout=0.2) is None, "receive_own_messages=False still showed our own frame"


def test_receive_own_messages_true_shows_own_frame(open_bus):
    bus = open_bus(receive_own_messages=True)
    bus.send(can.Message(arbitration_id=0x55, is_extended_id=False, data=b"\x01\x02"))
    got = _recv_data(bus)
    assert got is not None and got.arbitration_id == 0x55 and bytes(got.data) == b"\x01\x02"
    assert got.is_rx is False


def test_codec_on_the_wire(open_bus):
    pedals = Network.from_file(paths.DBC_DEFAULT).message("DRIVER_Pedals")
    codec = pedals.codec
    tx, rx = open_bus(), open_bus()
    values = {"AccelPedalPos": 42.5, "BrakePedalPos": 7.25, "PedalValid": 1}
    payload = codec.encode(values, 5)
    assert len(payload) == pedals.length

    tx.send(can.Message(arbitration_id=pedals.frame_id, is_extended_id=pedals.is_extended_id, data=payload))
    got = _recv_data(rx)
    assert got is not None and got.arbitration_id == pedals.frame_id
    out: dict = {}
    assert codec.decode(bytes(got.data), out) == 5  # CRC ok, alive counter back
    assert out["AccelPedalPos"] == pytest.approx(42.5)
    assert out["BrakePedalPos"] == pytest.approx(7.25)
    assert out["PedalValid"] == 1

    corrupted = bytearray(payload)
    corrupted[0] ^= 0x04  # one bit of AccelPedalPos
    tx.send(can.Message(arbitration_id=pedals.frame_id, is_extended_id=pedals.is_extended_id,
                        data=bytes(corrupted)))
    got = _recv_data(rx)
    assert got is not None and bytes(got.data) == bytes(corrupted)
    assert codec.decode(bytes(got.data), {}) == CRC_MISMATCH


@pytest.mark.realtime
def test_kernel_bcm_cyclic_sender_period(open_bus):
    """python-can's send_periodic on socketcan is the kernel's BCM; loose bounds under emulation."""
    period = 0.010
    tx, rx = open_bus(), open_bus()
    task = tx.send_periodic(can.Message(arbitration_id=0x200, is_extended_id=False, data=b"\x11" * 8), period)
    try:
        assert type(task).__module__.startswith("can.interfaces.socketcan"), type(task)
        stamps = []
        first = _recv_data(rx)
        assert first is not None, "no cyclic frame arrived"
        end = first.timestamp + 1.0
        while True:
            msg = _recv_data(rx, timeout=0.5)
            assert msg is not None, f"cyclic frames stopped after {len(stamps)}"
            if msg.arbitration_id != 0x200:
                continue
            stamps.append(msg.timestamp)
            if msg.timestamp >= end:
                break
    finally:
        task.stop()
    intervals = [b - a for a, b in zip([first.timestamp, *stamps], stamps)]
    mean = statistics.fmean(intervals)
    p99 = sorted(intervals)[min(len(intervals) - 1, round(0.99 * (len(intervals) - 1)))]
    jitter_p99 = sorted(abs(i - period) for i in intervals)[round(0.99 * (len(intervals) - 1))]
    print(f"\nBCM cyclic 10 ms on {CHANNEL}: {len(intervals)} intervals, mean {mean * 1e3:.3f} ms, "
          f"p99 {p99 * 1e3:.3f} ms, |error| p99 {jitter_p99 * 1e3:.3f} ms, "
          f"min {min(intervals) * 1e3:.3f} ms, max {max(intervals) * 1e3:.3f} ms")
    assert abs(mean - period) <= 0.10 * period, f"mean period {mean * 1e3:.3f} ms is not within 10 % of 10 ms"
    time.sleep(0.05)
    while rx.recv(timeout=0) is not None:  # drain what was queued before the stop
        pass
    assert _recv_data(rx, timeout=0.1) is None, "the BCM task still sends after stop()"


class _PedalSender:
    """The smallest ECU: DRIVER sending DRIVER_Pedals every 10 ms, paced by our real-time runtime."""

    node, period_s, rx = "DRIVER", 0.01, {}
    tx = {"DRIVER_Pedals": ("AccelPedalPos", "BrakePedalPos", "PedalValid")}

    def step(self, t_s, rx):
        return {"DRIVER_Pedals": {"AccelPedalPos": 10.0, "BrakePedalPos": 0.0, "PedalValid": 1}}


def _period_stats(stamps: list[float], period: float) -> dict:
    intervals = [b - a for a, b in zip(stamps, stamps[1:])]
    errors = sorted(abs(i - period) for i in intervals)
    return {"n": len(intervals), "mean_ms": statistics.fmean(intervals) * 1e3,
            "err_p50_ms": errors[len(errors) // 2] * 1e3,
            "err_p99_ms": errors[round(0.99 * (len(errors) - 1))] * 1e3, "err_max_ms": errors[-1] * 1e3}


@pytest.mark.realtime
def test_our_scheduler_against_the_kernel_bcm_side_by_side(open_bus):
    """Both 10 ms senders at once on vcan0, timed by one receiver's kernel timestamps."""
    from hil.buses.connect import python_can_connect
    from hil.runtime.realtime import RealtimeRun

    network = Network.from_file(paths.DBC_DEFAULT)
    pedals = network.message("DRIVER_Pedals").frame_id
    stamps: dict[int, list[float]] = {pedals: [], 0x200: []}

    def on_frame(msg):
        if msg.arbitration_id in stamps:
            stamps[msg.arbitration_id].append(msg.timestamp)

    notifier = can.Notifier(open_bus(), [on_frame])  # a reader thread: a 3 s backlog would overflow the socket
    task = open_bus().send_periodic(can.Message(arbitration_id=0x200, is_extended_id=False, data=b"\x11" * 8), 0.010)
    try:
        with RealtimeRun(network, [_PedalSender()], python_can_connect("socketcan", CHANNEL)) as run:
            run.run(3.0)
        time.sleep(0.1)
    finally:
        task.stop()
        notifier.stop()
    t_end = stamps[pedals][-1]  # compare over the same window
    ours = _period_stats(stamps[pedals], 0.010)
    bcm = _period_stats([t for t in stamps[0x200] if stamps[pedals][0] <= t <= t_end], 0.010)
    for name, st in (("ours (RealtimeRun)", ours), ("kernel BCM", bcm)):
        print(f"\n10 ms sender on {CHANNEL}, {name}: {st['n']} intervals, mean {st['mean_ms']:.3f} ms, "
              f"|error| p50 {st['err_p50_ms']:.3f} p99 {st['err_p99_ms']:.3f} max {st['err_max_ms']:.3f} ms")
    # 300 frames in 3 s: DRIVER's phase is 8 ms, so 0.008 + k * 0.010 s <= 3 s; none lost by our sender
    assert ours["n"] == 299
    assert abs(ours["mean_ms"] - 10.0) <= 1.0 and abs(bcm["mean_ms"] - 10.0) <= 1.0
    assert run.timing()["messages"]["DRIVER_Pedals"]["count"] == 300


def test_error_frame_sent_by_one_bus_reaches_error_filtered_bus(open_bus):
    tx = open_bus()
    rx = open_bus()  # python-can sets CAN_RAW_ERR_FILTER to all error classes by default
    rx_ignoring = open_bus(ignore_rx_error_frames=True)
    err = can.Message(arbitration_id=0x004, is_extended_id=False, is_error_frame=True,
                      data=bytes([0, 0x10, 0, 0, 0, 0, 0, 0]))  # CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE
    try:
        tx.send(err)
    except can.CanOperationError as exc:
        pytest.skip(f"this kernel refuses error frames from user space on vcan: {exc}")
    got = rx.recv(timeout=1.0)
    if got is None:
        pytest.skip("vcan did not deliver a user-space error frame to a socket with CAN_RAW_ERR_FILTER set")
    assert got.is_error_frame
    assert got.arbitration_id == 0x004 and bytes(got.data) == bytes(err.data)
    assert rx_ignoring.recv(timeout=0.2) is None, "ignore_rx_error_frames=True still received the error frame"


def test_send_on_a_vanished_interface_raises(open_bus):
    bus = open_bus()
    bus.send(can.Message(arbitration_id=0x10, is_extended_id=False, data=b"\x00"))
    try:
        _ip("link", "del", CHANNEL)
        assert not (Path("/sys/class/net") / CHANNEL).exists()
        with pytest.raises((can.CanOperationError, OSError)) as raised:
            bus.send(can.Message(arbitration_id=0x10, is_extended_id=False, data=b"\x01"), timeout=0.5)
        print(f"\nsend after 'ip link del {CHANNEL}': {type(raised.value).__name__}: {raised.value}")
        assert isinstance(raised.value, (can.CanOperationError, OSError))
    finally:
        _ensure_vcan0()
    # the recreated interface works for new buses
    tx, rx = open_bus(), open_bus()
    tx.send(can.Message(arbitration_id=0x11, is_extended_id=False, data=b"\x02"))
    got = _recv_data(rx)
    assert got is not None and got.arbitration_id == 0x11


def _hil(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    import sys
    return subprocess.run([sys.executable, "-m", "hil.cli", *args], capture_output=True, text=True, timeout=timeout)


#: the six-process run's length (s): long enough for every cyclic message (the slowest: 100 ms)
PROCESS_RUN_S = 4.0


def _log_frames(path: Path) -> list[tuple[float, int, bytes]]:
    """``(timestamp s, frame id, data)`` of every line of a candump log."""
    frames = []
    for line in path.read_text().splitlines():
        stamp, _, frame = line.split()
        can_id, _, data = frame.partition("#")
        frames.append((float(stamp.strip("()")), int(can_id, 16), bytes.fromhex(data)))
    return frames


def _run_time_origin(frames, network: Network) -> float:
    """The log time of the bench's tick 0: its first BENCH_Control frame minus the ElapsedTime it carries."""
    control, values = network.message("BENCH_Control"), {}
    for stamp, can_id, data in frames:
        if can_id == control.frame_id and control.codec.decode(data, values) >= 0:
            return stamp - values["ElapsedTime"]
    raise AssertionError("no BENCH_Control frame in the log")


def _counter_gaps(frames, network: Network, t0: float) -> list[tuple[str, float, float]]:
    """``(message, from s, to s)`` in run time: consecutive frames of a message whose alive counters
    do not follow (a repeat is 16 frames lost: the 4-bit counter wrapped). Cyclic messages only:
    NODE_Leave is one event frame per leaving node, each counting from 0."""
    by_id = {m.frame_id: m for m in network.messages if m.codec.layout.counter_signal and m.cycle_time_ns}
    last: dict[int, tuple[float, int]] = {}
    gaps = []
    for stamp, can_id, data in frames:
        message = by_id.get(can_id)
        if message is None:
            continue
        counter = message.counter_of(data)
        if can_id in last and (counter - last[can_id][1]) % 16 != 1:
            gaps.append((message.name, last[can_id][0] - t0, stamp - t0))
        last[can_id] = (stamp, counter)
    return gaps


def _reported(gap: tuple[str, float, float], timing: dict, slack_s: float) -> bool:
    """A deadline miss (of any process: the sender's, or the recorder's while its socket filled up) or a
    machine stall the run reports overlaps the gap. Beyond the listed misses the count reports it."""
    _, start, end = gap
    spans = [(m["t_s"], m["t_s"] + m["late_ms"] / 1e3) for m in timing["deadline_miss_list"]]
    spans += [(e["stall"]["t_s"], e["stall"]["t_s"] + e["stall"]["ms"] / 1e3)
              for e in timing["deadline_misses_explained"]]
    if any(a - slack_s <= end and b + slack_s >= start for a, b in spans):
        return True
    listed = timing["deadline_miss_list"]
    return timing["deadline_misses"] > len(listed) and bool(listed) and start >= listed[-1]["t_s"]


@pytest.mark.slow
@pytest.mark.realtime
def test_our_ecus_as_processes_on_vcan0(tmp_path):
    """The bench on the kernel's CAN stack: one process per ECU, kernel acceptance filters, a log with
    every cyclic message, and no counter gap in it that the run does not report. Emulation is slow:
    this checks function, not timing (the ECUs fall behind and catch up)."""
    _ensure_vcan0()
    log = tmp_path / "vcan.log"
    done = _hil("run", "conv-100kw", "--cycle", "hwfet", "--duration", str(PROCESS_RUN_S), "--json", "--realtime",
                "--processes", "--bus", "socketcan", "--channel", CHANNEL, "--log", str(log), timeout=170.0)
    # exit 1 only for deadline misses no stall explains: under emulation the guest's timing is loose
    assert done.returncode == 0 or (done.returncode == 1 and "deadline miss(es) no machine stall explains"
                                    in done.stderr and done.stderr.count("hil: error:") == 1), done.stderr
    import json
    result = json.loads(done.stdout)
    timing = result["timing"]
    network = Network.from_file(paths.DBC_DEFAULT)
    frames = _log_frames(log)
    t0 = _run_time_origin(frames, network)
    gaps = _counter_gaps(frames, network, t0)
    print(f"\nconv-100kw, {timing['processes']} processes on {timing['bus']}: wall {timing['wall_s']} s for "
          f"{PROCESS_RUN_S:g} s, {len(frames)} frames logged, {len(gaps)} counter gaps, deadline misses "
          f"{timing['deadline_misses']} ({timing['deadline_misses_unexplained']} unexplained), stalls "
          f"{timing['stalls']}, frames lost {timing['frames_lost']}; {timing['stall_monitor']}")
    assert timing["bus"] == f"socketcan:{CHANNEL}" and timing["processes"] == 6
    assert "silent_nodes" not in result and timing["frames_received"] > 0
    # every cyclic message of the vehicle's five ECU processes and of the bench is in the log
    from hil.cycles import load_cycle
    from hil.vehicles import load_vehicle
    sent = {"BENCH_Control"} | {name for ecu in load_vehicle("conv-100kw").build_ecus(load_cycle("hwfet"))
                                for name in ecu.tx}
    cyclic = {name for name in sent if network.message(name).cycle_time_ns}
    logged = {m.name for m in network.messages if m.frame_id in {can_id for _, can_id, _ in frames}}
    assert len(cyclic) >= 6 and cyclic <= logged, f"never logged: {sorted(cyclic - logged)}"
    silent = [g for g in gaps if not _reported(g, timing, slack_s=network.message(g[0]).cycle_time_ns / 1e9)]
    assert not silent, f"{len(silent)} counter gaps the run does not report, first {silent[:5]}"


@pytest.mark.slow
@pytest.mark.realtime
def test_a_vanishing_interface_stops_the_run_with_a_clear_error_and_keeps_the_log(tmp_path):
    import sys
    _ensure_vcan0()
    log = tmp_path / "cut.log"
    proc = subprocess.Popen([sys.executable, "-m", "hil.cli", "run", "glider", "--cycle", "udds", "--realtime",
                             "--bus", "socketcan", "--channel", CHANNEL, "--duration", "60", "--log", str(log)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120.0  # python starts slowly under emulation: wait for frames
        while time.monotonic() < deadline and proc.poll() is None and (
                not log.exists() or log.stat().st_size < 20_000):
            time.sleep(0.5)
        assert proc.poll() is None, proc.communicate()[1]
        _ip("link", "del", CHANNEL)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
        _ensure_vcan0()
    print(f"\nafter 'ip link del {CHANNEL}' mid-run: exit {proc.returncode}: {err.strip()}")
    assert proc.returncode == 2 and err.startswith("hil: error: ") and "Traceback" not in err
    assert "bus failed" in err or "No such device" in err
    lines = log.read_text().splitlines()
    assert lines and all(line.startswith("(") and "#" in line for line in lines)
