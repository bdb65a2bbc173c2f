"""Lockstep runtime: one process, a virtual clock, every frame over a LockstepBus.

Each tick: frames sent in the previous tick are delivered; every ECU due at
this tick decodes what it received, steps, and sends what is due; snapshots
are recorded. Deterministic: ECUs run in a fixed order and time is integer
nanoseconds, so the same run gives the same trace byte for byte.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import can

from hil.bus_timing import BusTimingModel
from hil.buses.lockstep import LockstepChannel
from hil.clock import VirtualClock
from hil.ecu import Ecu, EcuHost, common_tick_ns
from hil.errors import StepError
from hil.faults import FaultInjector
from hil.network import Network
from hil.results import History
from hil.schedule import to_ns

Progress = Callable[[float], None]


class LockstepRun:
    """A set of ECUs on one lockstep channel, ready to run for a duration."""

    def __init__(self, network: Network, ecus: Sequence[Ecu], save_interval: int = 1,
                 bitrate_bps: int | None = None, faults: FaultInjector | None = None) -> None:
        """``bitrate_bps`` times every frame on a modelled CAN wire (load, latency, late frames);
        ``faults`` sits between every host and the channel, on the virtual clock."""
        self.network = network
        self.clock = VirtualClock()
        self.channel = LockstepChannel(self.clock)
        self.tick_ns = common_tick_ns(network, ecus)
        self.hosts: list[EcuHost] = []
        connect = self.channel.connect if faults is None else faults.wrap(self.channel.connect, self.clock)
        try:
            for ecu in ecus:
                self.hosts.append(EcuHost(ecu, network, connect, self.tick_ns))
        except BaseException:
            self.close()
            raise
        self.bus_model = BusTimingModel(bitrate_bps) if bitrate_bps else None
        if self.bus_model is not None:
            self.channel.model_wire(self.bus_model, self.tick_ns)
        self.history = History(save_interval)
        self.wall_s = 0.0

    def add_listener(self, listener: can.Listener | Callable[[can.Message], None]) -> None:
        """Give every frame, in bus order, to a python-can listener (a log writer, say)."""
        self.channel.add_tap(listener.on_message_received if isinstance(listener, can.Listener) else listener)

    def run(self, duration_s: float, progress: Progress | None = None) -> History:
        """Run ticks 0..N covering ``[0, duration_s]``; returns the history."""
        n_ticks = to_ns(duration_s) // self.tick_ns + 1
        tick = self.tick_ns
        hosts = self.hosts
        snapshotters = [(h.node, h.ecu.snapshot) for h in hosts if hasattr(h.ecu, "snapshot")]
        history, interval = self.history, self.history.save_interval
        deliver, set_ns = self.channel.deliver, self.clock.set_ns
        report_every = max(1, n_ticks // 200)
        start = time.perf_counter()
        for k in range(n_ticks):
            t_ns = k * tick
            set_ns(t_ns)
            deliver()
            t_s = t_ns / 1e9
            for host in hosts:
                if k % host.every == 0:
                    host.receive(host.bus.drain())
                    try:
                        host.step(k, t_s)
                    except Exception as exc:
                        raise StepError(t_s, host.node, f"{type(exc).__name__}: {exc}") from exc
            if k % interval == 0:
                history.record(t_s, {node: snap() for node, snap in snapshotters})
            if progress is not None and k % report_every == 0:
                progress(t_s)
        set_ns(n_ticks * tick)
        deliver()  # the last tick's frames reach the bus (and the logs)
        self.channel.finish_model()
        self.wall_s = time.perf_counter() - start
        self.duration_s = duration_s
        return history

    def timing(self) -> dict:
        """Frame counts and speed of the last run (the ``timing`` block of the results)."""
        rejected = sum(h.stats.rejected for h in self.hosts)
        bus = {} if self.bus_model is None else {"bus_model": self._bus_report()}
        return bus | {
            "frames": self.channel.frames,
            "frames_rejected": rejected,
            "counter_gaps": sum(h.stats.counter_gaps for h in self.hosts),
            "tick_ms": self.tick_ns / 1e6,
            "wall_s": round(self.wall_s, 3),
            "realtime_factor": round(self.duration_s / self.wall_s, 1) if self.wall_s > 0 else None,
        }

    def _bus_report(self) -> dict:
        model = self.bus_model
        names = {m.frame_id: m.name for m in self.network.by_name.values()}
        latency = {names.get(fid, hex(fid)): {"mean_ms": round(st.mean_ns / 1e6, 4), "max_ms": round(st.max_ns / 1e6, 4)}
                   for (fid, _), st in sorted(model.latencies.items())}
        return {"bitrate_bps": model.bitrate_bps, "bus_load_pct": round(model.load_pct(round(self.duration_s * 1e9)), 2),
                "frames_late": self.channel.frames_late, "latency": latency}

    def close(self) -> None:
        for h in self.hosts:
            h.bus.shutdown()

    def __enter__(self) -> LockstepRun:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
