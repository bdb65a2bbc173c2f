"""Direct runtime (``--no-bus``): the lockstep schedule with signal values handed over instead of frames.

The same ECU objects, the same tick grid, the same send schedule (each
message at its DBC cycle time) and the same one-tick delivery delay as the
lockstep bus; what is skipped is packing, counters, CRC and decoding, so
values are not quantised to the DBC's scaling. For sweeps of thousands of
points. ``tests/hil/runtime/test_direct.py`` holds it to the bus path within
0.5 % on every shipped vehicle.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from hil.ecu import Ecu, common_tick_ns
from hil.errors import StepError
from hil.network import Network
from hil.results import History
from hil.schedule import every_ticks, to_ns

Progress = Callable[[float], None]


class _Node:
    """One ECU with its receive state (DBC start values until the first delivery) and its send slots."""

    def __init__(self, ecu: Ecu, network: Network, tick_ns: int) -> None:
        self.ecu = ecu
        self.every = every_ticks(to_ns(ecu.period_s), tick_ns)
        self.rx_state = {name: dict(network.message(name).start_values) for name in ecu.rx}
        self.slots = [[name, every_ticks(network.message(name).cycle_time_ns, tick_ns), {}] for name in ecu.tx]


class DirectRun:
    """ECUs stepped on the lockstep grid; what one sends in tick k, its receivers see in tick k+1."""

    def __init__(self, network: Network, ecus: Sequence[Ecu], save_interval: int = 1) -> None:
        self.tick_ns = common_tick_ns(network, ecus)
        self.nodes = [_Node(ecu, network, self.tick_ns) for ecu in ecus]
        self.receivers: dict[str, list[dict]] = {}
        for node in self.nodes:
            for name, state in node.rx_state.items():
                self.receivers.setdefault(name, []).append(state)
        self.history = History(save_interval)
        self.messages = 0
        self.wall_s = self.duration_s = 0.0

    def run(self, duration_s: float, progress: Progress | None = None) -> History:
        n_ticks = to_ns(duration_s) // self.tick_ns + 1
        snapshotters = [(n.ecu.node, n.ecu.snapshot) for n in self.nodes if hasattr(n.ecu, "snapshot")]
        history, interval = self.history, self.history.save_interval
        report_every = max(1, n_ticks // 200)
        pending: list[tuple[str, dict]] = []
        start = time.perf_counter()
        for k in range(n_ticks):
            self._deliver(pending)
            pending = []
            t_s = k * self.tick_ns / 1e9
            for node in self.nodes:
                if k % node.every == 0:
                    self._step(node, k, t_s, pending)
            if k % interval == 0:
                history.record(t_s, {name: snap() for name, snap in snapshotters})
            if progress is not None and k % report_every == 0:
                progress(t_s)
        self._deliver(pending)
        self.wall_s = time.perf_counter() - start
        self.duration_s = duration_s
        return history

    def _step(self, node: _Node, k: int, t_s: float, pending: list) -> None:
        try:
            out = node.ecu.step(t_s, node.rx_state)
        except Exception as exc:
            raise StepError(t_s, node.ecu.node, f"{type(exc).__name__}: {exc}") from exc
        for slot in node.slots:
            name, every = slot[0], slot[1]
            values = out.get(name)
            if values is not None:
                slot[2] = values
            if k % every == 0:
                pending.append((name, dict(slot[2])))  # a copy: the ECU may reuse its dict

    def _deliver(self, pending: list[tuple[str, dict]]) -> None:
        receivers = self.receivers
        for name, values in pending:
            for state in receivers.get(name, ()):
                state.update(values)
        self.messages += len(pending)

    def timing(self) -> dict:
        return {"bus": "none (--no-bus: signals handed over directly)", "messages": self.messages,
                "tick_ms": self.tick_ns / 1e6, "wall_s": round(self.wall_s, 3),
                "realtime_factor": round(self.duration_s / self.wall_s, 1) if self.wall_s > 0 else None}

    def close(self) -> None:
        pass

    def __enter__(self) -> DirectRun:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
