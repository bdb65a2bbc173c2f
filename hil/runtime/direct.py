"""Direct transport (``--no-bus``): the lockstep schedule with signal values handed over instead of frames.

The same ECU objects, the same tick grid, the same send schedule (each
message at its DBC cycle time, ``hil.ecu.TxSchedule``), the same phases and the
same delivery as the lockstep bus (to every node activated strictly later); what is skipped is packing, counters, CRC
and decoding, so values are not quantised to the DBC's scaling. For sweeps of
thousands of points. ``tests/hil/runtime/test_direct.py`` holds it to the bus
path within 0.5 %.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hil.runtime.clock import WallClock
from hil.ecu import Ecu, TxSchedule, common_tick_ns
from hil.errors import HilError
from hil.network import Network
from hil.runtime.loop import Activate, FrameListener, Run


class DirectNode:
    """One ECU with its receive state (DBC start values until the first delivery) and its send schedule."""

    def __init__(self, ecu: Ecu, network: Network, tick_ns: int) -> None:
        self.ecu = ecu
        self.node = ecu.node
        self.rx_state = {name: dict(network.message(name).start_values) for name in ecu.rx}
        self.tx = TxSchedule(ecu, network, tick_ns)
        self.every, self.phase_ticks, self.offset_ns = self.tx.every, self.tx.phase_ticks, self.tx.offset_ns


class DirectTransport:
    """ECUs stepped on the lockstep grid; what one sends, its receivers see at their next activation
    strictly later (later in the tick if their offset is larger, else in a later tick)."""

    bus_errors: tuple[type[BaseException], ...] = ()
    end_tick = None

    def __init__(self, network: Network, ecus: Sequence[Ecu]) -> None:
        self.tick_ns = common_tick_ns(network, ecus)
        self.wall_clock = WallClock()
        self.nodes = [DirectNode(ecu, network, self.tick_ns) for ecu in ecus]
        self.receivers: dict[str, list[dict]] = {}
        for node in self.nodes:
            for name, state in node.rx_state.items():
                self.receivers.setdefault(name, []).append(state)
        self.pending: list[tuple[tuple[dict, ...], Mapping[str, float]]] = []  # (receivers' states, values)
        self.messages = 0

    def add_listener(self, listener: FrameListener) -> None:
        raise HilError("--no-bus sends no frames: there is nothing to listen to")

    def activation(self, node: DirectNode) -> Activate:
        step, rx_state, due, pending = node.ecu.step, node.rx_state, node.tx.due, self.pending
        targets = {slot.name: tuple(self.receivers.get(slot.name, ())) for slot in node.tx.slots}

        def activate(k: int, t_s: float) -> None:
            slots = due(step(t_s, rx_state), k)
            for slot in slots:
                # the values as they are now: the sender steps again only after the delivery
                pending.append((targets[slot.name], slot.values))
        return activate

    def start(self, t0_ns: int) -> None:
        self.pending.clear()

    def begin_tick(self, k: int) -> None:
        """What was handed over since the last delivery (in tick k-1) reaches its receivers."""
        pending = self.pending
        if pending:
            for states, values in pending:
                for state in states:
                    state.update(values)
            self.messages += len(pending)
            pending.clear()

    def begin_phase(self, t_ns: int) -> None:
        """What the tick's earlier groups handed over reaches its receivers."""
        self.begin_tick(0)

    def finish(self, n_ticks: int) -> None:
        self.begin_tick(n_ticks)

    def stop(self) -> None:
        pass

    def timing(self, duration_s: float, wall_s: float, reports: dict) -> dict:
        return reports | {
            "bus": "none (--no-bus: signals handed over directly)", "messages": self.messages,
            "tick_ms": self.tick_ns / 1e6, "wall_s": round(wall_s, 3),
            "realtime_factor": round(duration_s / wall_s, 1) if wall_s > 0 else None}

    def close(self) -> None:
        pass


class DirectRun(Run):
    """ECUs on the direct transport, ready to run for a duration."""

    def __init__(self, network: Network, ecus: Sequence[Ecu], save_interval: int = 1) -> None:
        super().__init__(DirectTransport(network, ecus), save_interval)  # type: ignore[arg-type]
