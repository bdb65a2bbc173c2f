"""Fixtures for the fault package's tests: a lockstep channel whose endpoints pass an injector."""

from __future__ import annotations

import can
import pytest

from hil.buses.lockstep import LockstepChannel
from hil.runtime.clock import VirtualClock
from hil.faults import FaultInjector, parse_fault

TICK_NS = 10_000_000


class Wire:
    """``send(node, name, tick)`` a message's frame at a tick; ``frames`` what the bus carried."""

    def __init__(self, network, specs):
        self.network, self.clock = network, VirtualClock()
        self.channel = LockstepChannel(self.clock)
        self.injector = FaultInjector(network, [parse_fault(s, network) for s in specs])
        self.connect = self.injector.wrap(self.channel.connect, self.clock)
        self.buses: dict[str, can.BusABC] = {}
        self.frames: list[tuple[int, can.Message]] = []
        self.channel.add_tap(lambda msg: self.frames.append((self.clock.now_ns(), msg)))

    def bus(self, node: str) -> can.BusABC:
        if node not in self.buses:
            self.buses[node] = self.connect(node, None)
        return self.buses[node]

    def send(self, node: str, name: str, tick: int, **values) -> None:
        self.clock.set_ns(tick * TICK_NS)
        m = self.network.message(name)
        data = m.codec.encode({**m.start_values, **values}, tick & 15)
        self.bus(node).send(can.Message(arbitration_id=m.frame_id, data=data, is_extended_id=m.is_extended_id))
        self.channel.deliver()

    def close(self) -> None:
        for bus in self.buses.values():
            bus.shutdown()


@pytest.fixture
def wire(network):
    made = []

    def _wire(*specs):
        made.append(Wire(network, specs))
        return made[-1]
    yield _wire
    for w in made:
        w.close()
