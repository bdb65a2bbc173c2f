"""Kinds aimed at a node: they act on every frame sent, before the message kinds."""

from __future__ import annotations

import can

from hil.buses.wire_timing import MAX_BITRATE_BPS, frame_bits
from hil.faults.registry import NODE, Fault, Frame, Outcome, register
from hil.faults.spec import FaultSpec, FaultSpecError, integer_option, number_option
from hil.network import Network

BABBLE_RATE_PER_S = 1000.0
#: more flood frames per second than any classical CAN bus carries: 1 Mbit/s of its shortest frames
#: (no data, 11-bit id, no stuff bits: 47 bits), about 21277
BABBLE_RATE_MAX_PER_S = MAX_BITRATE_BPS / frame_bits(0, False, stuffing="none")


@register
class Babble(Fault):
    """The node floods ``id`` from its own endpoint; a frame that would lose arbitration to it is taken."""

    kind = "babble"
    target = NODE
    options = {"id": integer_option("the identifier flooded (default 0x000)"),
               "rate": number_option(f"flood frames per second (default {BABBLE_RATE_PER_S:g}, at most "
                                     f"{BABBLE_RATE_MAX_PER_S:.0f}: a 1 Mbit/s bus's shortest frames)")}
    effect = ("the node floods `id`; every frame of lower priority, and the node's own, "
              "loses arbitration")

    @classmethod
    def check(cls, spec: FaultSpec, network: Network) -> None:
        rate = spec.options.get("rate", BABBLE_RATE_PER_S)
        if not 0.0 < rate <= BABBLE_RATE_MAX_PER_S:
            raise FaultSpecError.of(spec, f"rate={rate:g}: expected flood frames per second above 0 and at most "
                                          f"{BABBLE_RATE_MAX_PER_S:.0f} (a {MAX_BITRATE_BPS / 1e6:g} Mbit/s bus, the "
                                          "fastest classical CAN, carries no more of its shortest frames)")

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
