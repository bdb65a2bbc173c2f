"""hil.own_frames: the bench's own messages from another sender, before the run (an error) and during it
(the DUT verdict's foreign senders); over python-can's virtual bus, in this process."""

import threading
import time
import uuid

import can
import pytest

from hil.cycles import load_cycle
from hil.ecu import EcuHost
from hil.errors import HilError
from hil.faults import fault_specs
from hil.own_frames import OwnWatch, SentLog, listen_for_bench, log_sends
from hil.runtime.runner import run_realtime
from hil.vehicles import load_vehicle


def test_the_log_takes_each_sent_frame_back_once_and_keeps_a_window():
    log = SentLog(window=2)
    log.add(0x80, b"\x01")
    log.add(0x80, bytearray(b"\x01"))
    assert log.take(0x80, bytearray(b"\x01")) and log.take(0x80, b"\x01") and not log.take(0x80, b"\x01")
    assert not log.take(0x81, b"\x01")  # same payload, another message
    for payload in (b"a", b"b", b"c"):  # the oldest falls out of a full window
        log.add(0x90, payload)
    assert not log.take(0x90, b"a") and log.take(0x90, b"b") and log.take(0x90, b"c")


def test_a_watch_counts_only_the_frames_this_process_did_not_send():
    log = SentLog()
    watch = OwnWatch("VDS", log)
    check = watch.check("VDS_Status", 0xC8)
    log.add(0xC8, b"ours")
    watch.t_s = 1.5
    assert check(b"ours", {}) == -1 and watch.report() == []  # our echo: never acted on, not foreign
    for t in (2.0, 2.01):
        watch.t_s = t
        assert check(b"theirs", {}) == -1
    [entry] = watch.report()
    assert entry["message"] == "VDS_Status" and entry["frame_id"] == "0x0C8" and entry["node"] == "VDS"
    assert (entry["frames"], entry["first_s"], entry["last_s"]) == (2, 2.0, 2.01)


def test_log_sends_notes_what_a_bus_sends_and_passes_it_on():
    channel, log = f"own-{uuid.uuid4()}", SentLog()
    with can.Bus(interface="virtual", channel=channel) as bus, can.Bus(interface="virtual", channel=channel) as peer:
        log_sends(bus, log).send(can.Message(arbitration_id=0x50, data=b"\x05", is_extended_id=False))
        assert peer.recv(1.0).data == b"\x05" and log.take(0x50, b"\x05")


def _sender(channel, frame_id, after_s, until, after_frame=None):
    """Another bench on the channel: a frame of ``frame_id`` every 10 ms from ``after_s`` on (after
    the first frame of ``after_frame``, when given)."""
    def send():
        with can.Bus(interface="virtual", channel=channel) as bus:
            while after_frame is not None and not until.is_set():
                msg = bus.recv(0.1)
                if msg is not None and msg.arbitration_id == after_frame:
                    break
            time.sleep(after_s)
            while not until.is_set():
                bus.send(can.Message(arbitration_id=frame_id, data=bytes(8), is_extended_id=False))
                time.sleep(0.01)
    thread = threading.Thread(target=send, daemon=True)
    thread.start()
    return thread


@pytest.mark.parametrize("message", ["BENCH_Control", "VDS_Status"])
def test_listening_stops_for_another_bench_or_a_message_of_ours(network, message):
    channel, stop = f"own-{uuid.uuid4()}", threading.Event()
    with can.Bus(interface="virtual", channel=channel) as bus:
        _sender(channel, network.message(message).frame_id, 0.0, stop)
        try:
            with pytest.raises(HilError, match=f"another bench is on virtual:x: .*{message}") as err:
                listen_for_bench(bus, network, [network.message("VDS_Status").frame_id], "virtual:x", time.monotonic)
        finally:
            stop.set()
    assert "\n" not in str(err.value)


def test_listening_passes_a_bus_without_the_bench_messages(network):
    channel, stop = f"own-{uuid.uuid4()}", threading.Event()
    with can.Bus(interface="virtual", channel=channel) as bus:
        _sender(channel, network.message("HVSC_MotorCmd").frame_id, 0.0, stop)  # an outside DUT's frames
        try:
            start = time.monotonic()
            listen_for_bench(bus, network, [network.message("VDS_Status").frame_id], "virtual:x", time.monotonic,
                             listen_s=0.1)
            assert time.monotonic() - start >= 0.1
        finally:
            stop.set()


def test_a_host_keeps_its_own_frames_out_of_its_inputs(network):
    class Vds:
        node, period_s, tx, rx = "VDS", 0.01, {"VDS_Status": ("VehicleSpeed",)}, {}

        def step(self, t_s, rx):
            return {"VDS_Status": {"VehicleSpeed": 1.0}}
    channel, log = f"own-{uuid.uuid4()}", SentLog()
    host = EcuHost(Vds(), network, lambda node, ids: log_sends(can.Bus(interface="virtual", channel=channel), log),
                   10_000_000, log)
    try:
        assert network.message("VDS_Status").frame_id in host.rx_ids  # taken, so it can be watched
        host.step(0, 0.0)
        sent = [(fid, data) for (fid, data) in log._pending]
        host.receive_frames(sent)  # udp_multicast hands the sender its frame back
        host.receive_frames([(sent[0][0], bytes(8))])  # another sender's
        assert [e["frames"] for e in host.own.report()] == [1] and "VDS_Status" not in host.rx_state
    finally:
        host.bus.shutdown()


@pytest.mark.realtime
def test_a_bench_that_appears_during_the_run_is_a_foreign_sender(network):
    """Another bench's BENCH_Control from 0.3 s into a 1.5 s real-time run (after the bench's first):
    the run goes on, the DUT verdict fails it with the message's entry."""
    channel, stop = f"own-{uuid.uuid4()}", threading.Event()
    control = network.message("BENCH_Control").frame_id
    _sender(channel, control, 0.3, stop, after_frame=control)
    try:
        result = run_realtime(load_vehicle("glider"), load_cycle("udds"), network, "virtual", channel,
                              duration_s=1.5, stall_monitor=False)
    finally:
        stop.set()
    [entry] = result.dut["foreign_senders"]
    assert entry["message"] == "BENCH_Control" and entry["node"] == "BENCH" and entry["frames"] >= 50
    assert 0.2 <= entry["first_s"] <= 1.0 and result.dut["failed"]
    assert result.dut["failures"][-1].startswith(f"foreign sender: {entry['frames']} frame(s) of 1 message(s)")


@pytest.mark.realtime
def test_a_bench_alone_on_its_channel_has_no_foreign_sender(network):
    result = run_realtime(load_vehicle("glider"), load_cycle("udds"), network, "virtual", f"own-{uuid.uuid4()}",
                          duration_s=0.5, stall_monitor=False)
    assert result.dut["foreign_senders"] == [] and not result.dut["failed"]


@pytest.mark.realtime
def test_a_flood_of_an_unknown_id_is_a_foreign_sender_unless_the_bench_injected_it(network):
    """Another sender floods id 0x7FF (not in the DBC) from the bench's start: an entry without a message.
    The bench's own babble fault floods id 0x000 through its endpoints: those frames are its own."""
    channel, stop = f"own-{uuid.uuid4()}", threading.Event()
    _sender(channel, 0x7FF, 0.0, stop, after_frame=network.message("BENCH_Control").frame_id)
    try:
        result = run_realtime(load_vehicle("glider"), load_cycle("udds"), network, "virtual", channel,
                              duration_s=1.0, stall_monitor=False, faults=fault_specs(["babble:HVSC@0.3s+0.3s"],
                                                                                      [], network))
    finally:
        stop.set()
    [entry] = result.dut["foreign_senders"]
    assert (entry["frame_id"], entry["message"], entry["expected"]) == ("0x7FF", None, False)
    assert entry["frames"] >= 50 and entry["first_s"] < 0.2
    assert result.dut["failed"] and "id 0x7FF" in result.dut["failures"][-1]
