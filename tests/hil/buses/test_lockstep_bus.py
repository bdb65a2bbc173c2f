"""hil.buses.lockstep: a python-can bus whose frames arrive one tick later."""

from __future__ import annotations

import can
import pytest

from hil.buses.lockstep import LockstepBus, LockstepChannel
from hil.runtime.clock import VirtualClock


@pytest.fixture
def clock():
    return VirtualClock()


@pytest.fixture
def channel(clock):
    return LockstepChannel(clock)


@pytest.fixture
def open_buses():
    buses = []
    yield buses
    for bus in buses:
        bus.shutdown()


@pytest.fixture
def connect(channel, open_buses):
    def _connect(name, rx_ids=None, ch=None):
        bus = (ch or channel).connect(name, rx_ids)
        open_buses.append(bus)
        return bus
    return _connect


def frame(arb_id, data=b"\x01", **kw):
    return can.Message(arbitration_id=arb_id, data=data, is_extended_id=False, **kw)


def test_is_a_python_can_bus(connect):
    bus = connect("a")
    assert isinstance(bus, can.BusABC)
    assert isinstance(bus, LockstepBus)
    assert "can0" in bus.channel_info


def test_frame_arrives_only_after_deliver(channel, connect):
    tx, rx = connect("tx"), connect("rx")
    tx.send(frame(0x100, b"\xaa"))
    assert rx.recv(0) is None
    assert rx.drain() == []
    assert channel.deliver() == 1
    got = rx.recv(0)
    assert got is not None and got.arbitration_id == 0x100 and bytes(got.data) == b"\xaa"
    assert rx.recv(0) is None


def test_sender_does_not_receive_its_own_frame(channel, connect):
    tx, rx = connect("tx"), connect("rx")
    tx.send(frame(0x100))
    channel.deliver()
    assert tx.recv(0) is None
    assert rx.recv(0) is not None


def test_sender_does_not_receive_its_own_frame_with_filter(channel, connect):
    tx = connect("tx", rx_ids=[0x100])
    rx = connect("rx", rx_ids=[0x100])
    tx.send(frame(0x100))
    channel.deliver()
    assert tx.drain() == []
    assert len(rx.drain()) == 1


def test_acceptance_filter(channel, connect):
    tx = connect("tx")
    only_100 = connect("a", rx_ids=[0x100])
    both = connect("b", rx_ids={0x100, 0x200})
    none = connect("c", rx_ids=[])
    for arb_id in (0x100, 0x200, 0x300):
        tx.send(frame(arb_id))
    channel.deliver()
    assert [m.arbitration_id for m in only_100.drain()] == [0x100]
    assert [m.arbitration_id for m in both.drain()] == [0x100, 0x200]
    assert none.drain() == []


def test_promiscuous_endpoint_gets_everything(channel, connect):
    early = connect("early")  # before any filtered endpoint exists
    connect("filtered", rx_ids=[0x100])
    late = connect("late")    # after the routes were made
    connect("filtered2", rx_ids=[0x200])
    tx = connect("tx", rx_ids=[0x7FF])
    ids = [0x100, 0x200, 0x300, 0x101]
    for arb_id in ids:
        tx.send(frame(arb_id))
    channel.deliver()
    assert [m.arbitration_id for m in early.drain()] == ids
    assert [m.arbitration_id for m in late.drain()] == ids


def test_frames_keep_send_order_across_senders(channel, connect):
    a, b, rx = connect("a"), connect("b"), connect("rx")
    a.send(frame(0x300, b"\x01"))
    b.send(frame(0x100, b"\x02"))
    a.send(frame(0x200, b"\x03"))
    channel.deliver()
    assert [bytes(m.data) for m in rx.drain()] == [b"\x01", b"\x02", b"\x03"]


def test_recv_zero_is_none_when_empty(connect):
    assert connect("a").recv(0) is None
    assert connect("b").recv(timeout=0.01) is None


def test_recv_and_drain_see_the_same_frames(channel, connect):
    tx, via_recv, via_drain = connect("tx"), connect("r"), connect("d")
    for i in range(5):
        tx.send(frame(0x100 + i, bytes([i])))
    channel.deliver()
    received = []
    while (m := via_recv.recv(0)) is not None:
        received.append(m)
    drained = via_drain.drain()
    assert len(received) == 5
    assert [m.arbitration_id for m in received] == [m.arbitration_id for m in drained]
    assert all(a.equals(b) for a, b in zip(received, drained))
    assert via_drain.drain() == [] and via_recv.recv(0) is None


def test_software_filters_apply_to_recv_and_drain(channel, connect):
    tx, r, d = connect("tx"), connect("r"), connect("d")
    filters = [{"can_id": 0x100, "can_mask": 0x7F0, "extended": False}]
    r.set_filters(filters)
    d.set_filters(filters)
    for arb_id in (0x105, 0x200, 0x10F):
        tx.send(frame(arb_id))
    channel.deliver()
    assert [m.arbitration_id for m in d.drain()] == [0x105, 0x10F]
    got = [r.recv(0), r.recv(0), r.recv(0)]
    assert [m.arbitration_id for m in got if m is not None] == [0x105, 0x10F]


def test_recv_zero_until_none_equals_drain_with_filters(channel, connect):
    tx, r, d = connect("tx"), connect("r"), connect("d")
    filters = [{"can_id": 0x100, "can_mask": 0x7FF}]
    r.set_filters(filters)
    d.set_filters(filters)
    tx.send(frame(0x200))
    tx.send(frame(0x100))
    channel.deliver()
    received = []
    while (m := r.recv(0)) is not None:
        received.append(m.arbitration_id)
    assert received == [m.arbitration_id for m in d.drain()] == [0x100]


def test_timestamps_come_from_the_clock_at_send_time(channel, clock, connect):
    tx, rx = connect("tx"), connect("rx")
    clock.set_ns(1_234_000_000)
    tx.send(frame(0x100))
    clock.set_ns(1_244_000_000)
    tx.send(frame(0x101))
    clock.set_ns(2_000_000_000)
    channel.deliver()
    stamps = [m.timestamp for m in rx.drain()]
    assert stamps == [pytest.approx(1.234, abs=1e-12), pytest.approx(1.244, abs=1e-12)]


def test_frames_carry_the_channel_name(clock, connect):
    ch = LockstepChannel(clock, name="pt-can")
    tx, rx = connect("tx", ch=ch), connect("rx", ch=ch)
    tx.send(frame(0x100))
    ch.deliver()
    assert rx.drain()[0].channel == "pt-can"


def test_taps_see_frames_in_send_order_on_deliver(channel, connect):
    seen = []
    channel.add_tap(seen.append)
    a, b = connect("a", rx_ids=[]), connect("b", rx_ids=[])
    a.send(frame(0x200, b"\x01"))
    b.send(frame(0x100, b"\x02"))
    a.send(frame(0x300, b"\x03"))
    assert seen == []
    channel.deliver()
    assert [(m.arbitration_id, bytes(m.data)) for m in seen] == [
        (0x200, b"\x01"), (0x100, b"\x02"), (0x300, b"\x03")]
    channel.deliver()
    assert len(seen) == 3
    assert channel.frames == 3


def test_deliver_counts(channel, connect):
    tx = connect("tx")
    assert channel.deliver() == 0
    tx.send(frame(1))
    tx.send(frame(2))
    assert channel.deliver() == 2
    assert channel.deliver() == 0
    assert channel.frames == 2


def test_shutdown_is_idempotent_and_stops_reception(channel, connect):
    tx, rx, other = connect("tx"), connect("rx"), connect("other", rx_ids=[0x100])
    rx.shutdown()
    rx.shutdown()
    other.shutdown()
    assert rx._is_shutdown and other._is_shutdown
    tx.send(frame(0x100))
    channel.deliver()
    assert rx.drain() == [] and rx.recv(0) is None
    assert other.drain() == []


def test_context_manager_shuts_down(channel, connect):
    tx = connect("tx")
    with channel.connect("rx") as rx:
        assert not rx._is_shutdown
    assert rx._is_shutdown
    tx.send(frame(0x100))
    channel.deliver()
    assert rx.drain() == []


def test_two_channels_never_share_frames(clock, connect):
    one, two = LockstepChannel(clock), LockstepChannel(clock)
    tx1, rx1 = connect("tx", ch=one), connect("rx", ch=one)
    tx2, rx2 = connect("tx", ch=two), connect("rx", ch=two)
    tx1.send(frame(0x100, b"\x01"))
    assert two.deliver() == 0
    assert rx2.drain() == []
    tx2.send(frame(0x100, b"\x02"))
    one.deliver()
    two.deliver()
    assert [bytes(m.data) for m in rx1.drain()] == [b"\x01"]
    assert [bytes(m.data) for m in rx2.drain()] == [b"\x02"]


def test_buffered_reader_as_tap(channel, connect):
    reader = can.BufferedReader()
    channel.add_tap(reader.on_message_received)
    tx = connect("tx")
    tx.send(frame(0x123, b"\x09"))
    assert reader.get_message(0) is None
    channel.deliver()
    got = reader.get_message(0)
    assert got is not None and got.arbitration_id == 0x123


def test_notifier_reads_from_a_lockstep_bus(channel, connect):
    tx, rx = connect("tx"), connect("rx")
    reader = can.BufferedReader()
    notifier = can.Notifier(rx, [reader], timeout=0.01)
    try:
        tx.send(frame(0x321, b"\x05\x06"))
        channel.deliver()
        got = reader.get_message(timeout=2.0)
    finally:
        notifier.stop(timeout=2.0)
    assert got is not None
    assert got.arbitration_id == 0x321 and bytes(got.data) == b"\x05\x06"


def test_send_frame_reaches_receivers_as_frames_and_taps_as_messages(channel, clock, connect):
    seen = []
    channel.add_tap(seen.append)
    tx, rx = connect("tx"), connect("rx", rx_ids=[0x100])
    clock.set_ns(20_000_000)
    tx.send_frame(0x100, False, b"\x01\x02")
    tx.send_frame(0x1ABCDE, True, b"\x03")
    assert rx.drain_frames() == [] and seen == []
    assert channel.deliver() == 2
    assert [(f[0], f[1]) for f in rx.drain_frames()] == [(0x100, b"\x01\x02")]
    assert [(m.arbitration_id, m.is_extended_id, bytes(m.data), m.dlc, m.channel) for m in seen] == [
        (0x100, False, b"\x01\x02", 2, "can0"), (0x1ABCDE, True, b"\x03", 1, "can0")]
    assert all(m.timestamp == pytest.approx(0.02, abs=1e-12) for m in seen)


def test_send_frame_and_send_are_one_stream_in_send_order(channel, connect):
    tx, rx = connect("tx"), connect("rx")
    tx.send_frame(0x100, False, b"\x01")
    tx.send(frame(0x200, b"\x02"))
    tx.send_frame(0x300, False, b"\x03")
    channel.deliver()
    got = [rx.recv(0) for _ in range(3)]
    assert [(m.arbitration_id, bytes(m.data)) for m in got] == [(0x100, b"\x01"), (0x200, b"\x02"), (0x300, b"\x03")]
    assert all(isinstance(m, can.Message) for m in got) and rx.recv(0) is None


def test_a_sent_message_is_handed_over_as_it_is(channel, connect):
    tx, rx = connect("tx"), connect("rx")
    msg = frame(0x100)
    tx.send(msg)
    channel.deliver()
    assert rx.drain()[0] is msg


def test_drain_frames_applies_software_filters(channel, connect):
    tx, rx = connect("tx"), connect("rx")
    rx.set_filters([{"can_id": 0x100, "can_mask": 0x7FF, "extended": False}])
    for arb_id in (0x100, 0x200):
        tx.send_frame(arb_id, False, b"\x01")
    channel.deliver()
    assert [f[0] for f in rx.drain_frames()] == [0x100]


def test_send_frame_after_shutdown_raises(connect):
    tx = connect("tx")
    tx.shutdown()
    with pytest.raises(can.CanOperationError):
        tx.send_frame(0x100, False, b"\x01")


def test_send_frame_is_not_received_by_its_sender(channel, connect):
    tx, rx = connect("tx"), connect("rx")
    tx.send_frame(0x100, False, b"\x01")
    channel.deliver()
    assert tx.drain_frames() == [] and len(rx.drain_frames()) == 1


def test_frame_taps_see_the_fields_of_every_frame_in_send_order(channel, clock, connect):
    """``add_frame_tap``: what a message tap sees, as ``(timestamp_s, frame_id, is_extended_id, data)``,
    for frames sent with ``send_frame`` and with ``send`` alike."""
    fields, messages = [], []
    channel.add_frame_tap(lambda *f: fields.append(f))
    channel.add_tap(messages.append)
    tx = connect("tx", rx_ids=[])
    clock.set_ns(20_000_000)
    tx.send_frame(0x100, False, b"\x01\x02")
    clock.set_ns(30_000_000)
    tx.send(frame(0x200, b"\x03"))
    tx.send_frame(0x1ABCDE, True, b"")
    assert fields == []
    channel.deliver()
    assert fields == [(m.timestamp, m.arbitration_id, m.is_extended_id, m.data) for m in messages]
    assert [f[:3] for f in fields] == [(0.02, 0x100, False), (0.03, 0x200, False), (0.03, 0x1ABCDE, True)]
