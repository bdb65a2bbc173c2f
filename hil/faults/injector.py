"""The injector: every frame an endpoint sends passes the active faults, dispatched through the kinds'
classes (:mod:`hil.faults.registry`)."""

from __future__ import annotations

from collections.abc import Sequence

import can

from hil.buses.faulty import FaultyBus
from hil.runtime.clock import Clock
from hil.ecu import Connect
from hil.faults.registry import NODE, REGISTRY, Fault, Frame, Outcome
from hil.faults.spec import FaultSpec, check_fault
from hil.network import Network
from hil.runtime.schedule import to_ns


class FaultInjector:
    """Applies a list of faults to every frame sent through the endpoints it wraps; ``faults`` are their
    run-time states (one :class:`Fault` subclass per kind), in the order of ``specs``."""

    def __init__(self, network: Network, specs: Sequence[FaultSpec]) -> None:
        for spec in specs:
            check_fault(spec, network)
        self.network = network
        self.specs = list(specs)
        self.faults: list[Fault] = [REGISTRY[s.kind](s, network) for s in specs]
        self._by_id: dict[int, list[Fault]] = {}
        for f in self.faults:
            if f.frame_id is not None:
                self._by_id.setdefault(f.frame_id, []).append(f)
        self._node_faults = [f for f in self.faults if f.target == NODE]
        self.clock: Clock | None = None
        self.t0_ns = 0
        self._scheduled: list[tuple[int, can.Message]] = []  # frames to put on the bus at a time

    def schedule_frame(self, t_s: float, msg: can.Message) -> None:
        """Put ``msg`` on the bus at ``t_s``, through the first endpoint that sends then and is none of its
        DBC receivers (an endpoint does not hear its own frames): test frames."""
        self._scheduled.append((to_ns(t_s), msg))
        self._scheduled.sort(key=lambda item: item[0])

    def wrap(self, connect: Connect, clock: Clock, t0_ns: int = 0) -> Connect:
        """``connect`` whose endpoints pass through the faults; run time is ``clock.now_ns() - t0_ns``."""
        self.clock, self.t0_ns = clock, t0_ns

        def faulty(node: str, rx_ids):
            return FaultyBus(connect(node, rx_ids), node, self)
        return faulty

    def now_ns(self) -> int:
        """Run time, ns."""
        return self.clock.now_ns() - self.t0_ns

    def offline(self, node: str) -> bool:
        """A fault (bus-off) keeps the node from sending and receiving."""
        now = self.now_ns()
        return any(f.offline(node, now) for f in self._node_faults)

    def send(self, node: str, bus: can.BusABC, msg: can.Message) -> None:
        """``node`` sends ``msg`` through its inner ``bus``: node faults, then its message's faults, in
        spec order; a fault that takes the frame ends the walk."""
        now = self.now_ns()
        scheduled = self._scheduled
        while scheduled and scheduled[0][0] <= now and node not in self._receivers(scheduled[0][1]):
            bus.send(scheduled.pop(0)[1])
        for f in self.faults:
            f.release(now)
        faults = self._by_id.get(msg.arbitration_id)
        if faults is None and not self._node_faults:
            bus.send(msg)
            return
        frame = Frame(node, bus, msg, now)
        for f in (*self._node_faults, *(faults or ())):
            outcome = f.apply(frame) if f.active(now) else f.idle(frame)
            if outcome is not Outcome.PASS:
                f.frames_affected += 1
                if outcome is Outcome.TAKEN:
                    return
        frame.send()

    def _receivers(self, msg: can.Message) -> frozenset[str]:
        m = self.network.by_id.get(msg.arbitration_id)
        return frozenset() if m is None else m.receivers

    def finish(self) -> None:
        """After the last tick (e.g. frames still held by a delay are lost with the run's end)."""
        for f in self.faults:
            f.finish()
