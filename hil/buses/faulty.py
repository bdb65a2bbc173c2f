"""A python-can bus with a fault injector between a node's endpoint and the bus it wraps."""

from __future__ import annotations

from typing import Protocol

import can


class FaultPath(Protocol):
    """What a :class:`FaultyBus` hands its frames to (``hil.faults.FaultInjector``)."""

    def send(self, node: str, bus: can.BusABC, msg: can.Message) -> None: ...

    def offline(self, node: str) -> bool: ...


class FaultyBus(can.BusABC):
    """A node's endpoint whose sent frames pass ``injector``; in bus-off it receives nothing."""

    def __init__(self, inner: can.BusABC, node: str, injector: FaultPath) -> None:
        self.inner, self.node, self._injector = inner, node, injector
        self.channel_info = f"{inner.channel_info} (faults)"
        super().__init__(channel=getattr(inner, "channel", None))

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self._injector.send(self.node, self.inner, msg)

    def _recv_internal(self, timeout: float | None):
        msg = self.inner.recv(timeout)
        if msg is not None and self._injector.offline(self.node):
            while self.inner.recv(0.0) is not None:
                pass
            return None, True
        return msg, True

    def drain(self) -> list[can.Message]:
        """Every waiting frame, none while the node is in bus-off."""
        frames = self.inner.drain() if hasattr(self.inner, "drain") else list(iter(lambda: self.inner.recv(0.0), None))
        return [] if frames and self._injector.offline(self.node) else frames

    def drain_frames(self) -> list[tuple]:
        """:meth:`drain` as the lockstep channel's frame tuples (the lockstep fast path)."""
        frames = self.inner.drain_frames()
        return [] if frames and self._injector.offline(self.node) else frames

    def shutdown(self) -> None:
        if self._is_shutdown:
            return
        self.inner.shutdown()
        super().shutdown()
