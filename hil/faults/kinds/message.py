"""Kinds aimed at a message: each acts on the frames of its message while it is active."""

from __future__ import annotations

from collections import deque

import can

from hil.faults.registry import Fault, Frame, Outcome, copy_msg, register
from hil.faults.spec import FaultSpec, FaultSpecError, time_option
from hil.network import Network
from hil.runtime.schedule import to_ns


@register
class Drop(Fault):
    """Takes frames off the bus; without a duration, only the first frame after the start."""

    kind = "drop"
    effect = "nothing (one frame, or every frame of the window)"

    def __init__(self, spec: FaultSpec, network: Network) -> None:
        super().__init__(spec, network)
        self.used = False  # a one-frame drop has taken its frame

    def active(self, now_ns: int) -> bool:
        return super().active(now_ns) and not (self.end_ns is None and self.used)

    def apply(self, frame: Frame) -> Outcome:
        self.used = True
        return Outcome.TAKEN


@register
class Delay(Fault):
    """Holds each frame ``by`` s and sends it on the next frame sent after it is due."""

    kind = "delay"
    options = {"by": time_option("how late each frame arrives (required, e.g. `by=50ms`)")}
    effect = "each frame `by` later, in order (what it holds when the window closes goes out at once)"

    @classmethod
    def check(cls, spec: FaultSpec, network: Network) -> None:
        if spec.options.get("by", 0.0) <= 0.0:
            raise FaultSpecError.of(spec, "a delay needs by=TIME (e.g. by=50ms)")

    def __init__(self, spec: FaultSpec, network: Network) -> None:
        super().__init__(spec, network)
        self.held: deque[tuple[int, can.BusABC, can.Message]] = deque()  # (due ns, inner bus, frame)

    def apply(self, frame: Frame) -> Outcome:
        self.held.append((frame.now_ns + to_ns(self.spec.options["by"]), frame.bus, frame.msg))
        return Outcome.TAKEN

    def release(self, now_ns: int) -> None:
        ended = self.end_ns is not None and now_ns >= self.end_ns
        while self.held and (ended or self.held[0][0] <= now_ns):
            _, bus, msg = self.held.popleft()
            bus.send(msg)

    def finish(self) -> None:
        """Frames still held are lost with the run's end."""
        self.held.clear()


@register
class Duplicate(Fault):
    kind = "duplicate"
    aliases = ("dup",)
    effect = "every frame twice"

    def apply(self, frame: Frame) -> Outcome:
        frame.copies = 2
        return Outcome.CHANGED


@register
class Corrupt(Fault):
    """Inverts the CRC byte."""

    kind = "corrupt"
    aliases = ("crc",)
    effect = "frames with a wrong CRC"

    @classmethod
    def check(cls, spec: FaultSpec, network: Network) -> None:
        if network.by_name[spec.message].codec.layout.crc_byte is None:
            raise FaultSpecError.of(spec, f"message {spec.message} has no CRC to corrupt")

    def apply(self, frame: Frame) -> Outcome:
        data = bytearray(frame.msg.data)
        data[self.network.by_name[self.spec.message].codec.layout.crc_byte] ^= 0xFF
        frame.msg = copy_msg(frame.msg, data)
        return Outcome.CHANGED


@register
class Freeze(Fault):
    """Writes the counter of the last frame before the start (or of the first one) into every frame."""

    kind = "freeze"
    effect = "the alive counter stuck at its last value (CRC valid)"

    @classmethod
    def check(cls, spec: FaultSpec, network: Network) -> None:
        if network.by_name[spec.message].codec.layout.counter_signal is None:
            raise FaultSpecError.of(spec, f"message {spec.message} has no alive counter to freeze")

    def __init__(self, spec: FaultSpec, network: Network) -> None:
        super().__init__(spec, network)
        self.value: int | None = None         # the counter written
        self.last_counter: int | None = None  # the counter of the last frame before the start

    def idle(self, frame: Frame) -> Outcome:
        self.last_counter = self._counter(frame.msg)
        return Outcome.PASS

    def apply(self, frame: Frame) -> Outcome:
        counter = self._counter(frame.msg)
        if self.value is None:
            self.value = counter if self.last_counter is None else self.last_counter
        name = self.network.by_id[frame.msg.arbitration_id].codec.layout.counter_signal
        frame.msg = self.rewrite(frame.msg, {name: self.value})
        return Outcome.CHANGED

    def _counter(self, msg: can.Message) -> int:
        return self.network.by_id[msg.arbitration_id].counter_of(msg.data)
