"""Kinds aimed at a node: they act on every frame sent, before the message kinds."""

from __future__ import annotations

import can

from hil.faults.registry import NODE, Fault, Frame, Outcome, register
from hil.faults.spec import FaultSpec, integer_option, number_option
from hil.network import Network

BABBLE_RATE_PER_S = 1000.0


@register
class Babble(Fault):
    """The node floods ``id`` from its own endpoint; a frame that would lose arbitration to it is taken."""

    kind = "babble"
    target = NODE
    options = {"id": integer_option("the identifier flooded (default 0x000)"),
               "rate": number_option(f"flood frames per second (default {BABBLE_RATE_PER_S:g})")}
    effect = ("the node floods `id`; every frame of lower priority, and the node's own, "
              "loses arbitration")

    def __init__(self, spec: FaultSpec, network: Network) -> None:
        super().__init__(spec, network)
        self.flood_ns = -1  # flood emitted up to this run time, ns

    @classmethod
    def acts_at(cls, spec: FaultSpec, network: Network) -> None:
        """Every node's endpoint: the others lose arbitration to the flood."""
        return None

    def apply(self, frame: Frame) -> Outcome:
        flood_id = int(self.spec.options.get("id", 0))
        if self.spec.target == frame.node and self.flood_ns < frame.now_ns:
            self._flood(frame.bus, frame.now_ns, flood_id)
        if frame.node == self.spec.target or frame.msg.arbitration_id > flood_id:
            return Outcome.TAKEN
        return Outcome.PASS

    def _flood(self, bus: can.BusABC, now_ns: int, flood_id: int) -> None:
        """The babbling node's frames from its last flood up to now, at ``rate`` per second."""
        rate = self.spec.options.get("rate", BABBLE_RATE_PER_S)
        since = max(self.flood_ns, self.start_ns)
        n = max(1, round((now_ns - since) * rate / 1e9)) if self.flood_ns >= 0 else 1
        self.flood_ns = now_ns
        for _ in range(n):
            bus.send(can.Message(arbitration_id=flood_id, is_extended_id=flood_id > 0x7FF,
                                 data=b"\xff" * 8, check=False))


@register
class BusOff(Fault):
    kind = "busoff"
    aliases = ("bus_off",)
    target = NODE
    effect = "nothing from the node, nothing to it; then it recovers"

    def apply(self, frame: Frame) -> Outcome:
        return Outcome.TAKEN if frame.node == self.spec.target else Outcome.PASS

    def offline(self, node: str, now_ns: int) -> bool:
        return node == self.spec.target and self.active(now_ns)
