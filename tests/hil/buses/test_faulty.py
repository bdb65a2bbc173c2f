"""hil.buses.faulty: a python-can bus that hands sent frames to a fault path and goes deaf when offline."""

from __future__ import annotations

import can

from hil.buses.faulty import FaultyBus
from hil.buses.lockstep import LockstepChannel
from hil.runtime.clock import VirtualClock


class Path:
    """A fault path that passes every frame and is offline when told."""

    def __init__(self):
        self.sent, self.off = [], False

    def send(self, node, bus, msg):
        self.sent.append((node, msg.arbitration_id))
        bus.send(msg)

    def offline(self, node):
        return self.off


def _pair():
    channel, path = LockstepChannel(VirtualClock()), Path()
    return channel, path, FaultyBus(channel.connect("a"), "a", path), FaultyBus(channel.connect("b"), "b", path)


def test_sends_through_the_path_and_receives_from_the_inner_bus():
    channel, path, a, b = _pair()
    assert isinstance(a, can.BusABC) and a.channel_info.endswith("(faults)")
    a.send(can.Message(arbitration_id=0x100, data=b"\x01", is_extended_id=False))
    channel.deliver()
    assert path.sent == [("a", 0x100)] and [m.arbitration_id for m in b.drain()] == [0x100]
    a.send(can.Message(arbitration_id=0x101, data=b"\x01", is_extended_id=False))
    channel.deliver()
    assert b.recv(0).arbitration_id == 0x101
    a.shutdown(), b.shutdown()


def test_offline_it_receives_nothing_and_loses_what_waited():
    channel, path, a, b = _pair()
    for arb_id in (0x100, 0x101):
        a.send(can.Message(arbitration_id=arb_id, data=b"\x01", is_extended_id=False))
    channel.deliver()
    path.off = True
    assert b.recv(0) is None and b.inner.recv(0) is None
    a.send(can.Message(arbitration_id=0x102, data=b"\x01", is_extended_id=False))
    channel.deliver()
    assert b.drain() == []
    a.shutdown(), b.shutdown()


def test_shutdown_is_idempotent_and_closes_the_inner_bus():
    _, _, a, b = _pair()
    a.shutdown()
    a.shutdown()
    assert a.inner._is_shutdown
    b.shutdown()


def test_drain_frames_passes_the_lockstep_frames_and_none_while_offline():
    channel, path, a, b = _pair()
    a.send(can.Message(arbitration_id=0x100, data=b"\x01", is_extended_id=False))
    channel.deliver()
    assert [(f[0], bytes(f[1])) for f in b.drain_frames()] == [(0x100, b"\x01")]
    a.send(can.Message(arbitration_id=0x101, data=b"\x01", is_extended_id=False))
    channel.deliver()
    path.off = True
    assert b.drain_frames() == [] and b.inner.drain_frames() == []
    a.shutdown(), b.shutdown()
