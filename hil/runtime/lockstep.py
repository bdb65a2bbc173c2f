"""Lockstep transport: one process, a virtual clock, every frame over a LockstepBus.

Each tick: frames sent in the previous tick are delivered; every ECU due at
this tick decodes what it received, steps, and sends what is due (the loop,
``hil/runtime/loop.py``, does the rest). ECUs with a phase (:mod:`hil.phases`)
run later in the tick, in groups by offset: before each group the virtual
clock moves to the group's instant and what the earlier groups sent is
delivered, so a frame reaches every node activated strictly after its sender. Deterministic: ECUs run in a fixed
order and time is integer nanoseconds, so the same run gives the same trace
byte for byte.
"""

from __future__ import annotations

import gc
from collections.abc import Callable, Sequence

from hil.buses.wire_timing import BusTimingModel
from hil.buses.lockstep import LockstepChannel
from hil.runtime.clock import VirtualClock, WallClock
from hil.ecu import Ecu, EcuHost, common_tick_ns
from hil.faults import FaultInjector
from hil.network import Network
from hil.runtime.loop import Activate, FrameListener, Run
from hil.runtime.realtime import normal_priority, realtime_priority


class LockstepTransport:
    """ECU hosts on one lockstep channel, on a virtual clock moved by the loop."""

    bus_errors: tuple[type[BaseException], ...] = ()
    end_tick = None

    def __init__(self, network: Network, ecus: Sequence[Ecu], bitrate_bps: int | None = None,
                 faults: FaultInjector | None = None) -> None:
        """``bitrate_bps`` times every frame on a modelled CAN wire (load, latency, late frames);
        ``faults`` sits between every host and the channel, on the virtual clock."""
        self.network = network
        self.clock = VirtualClock()
        self.wall_clock = WallClock()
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
        self.nodes = self.hosts
        #: ``begin_phase(t_ns)``: the clock moves to the group's instant and what the tick's earlier
        #: groups sent reaches its receivers (the channel's own method: the loop calls it per group)
        self.begin_phase: Callable[[int], object] = self.channel.deliver
        self.bus_model = BusTimingModel(bitrate_bps) if bitrate_bps else None
        if self.bus_model is not None:
            self.channel.model_wire(self.bus_model)

    def add_listener(self, listener: FrameListener) -> None:
        """Every frame, in bus order, when it is delivered."""
        self.channel.add_tap(listener)

    def add_frame_listener(self, listener) -> None:
        """:meth:`add_listener` for ``listener(timestamp_s, frame_id, is_extended_id, data)``: no
        ``can.Message`` is made for it."""
        self.channel.add_frame_tap(listener)

    def activation(self, host: EcuHost) -> Activate:
        receive, drain, step = host.receive_frames, host.bus.drain_frames, host.step  # type: ignore[attr-defined]

        def activate(k: int, t_s: float) -> None:
            frames = drain()
            if frames:
                receive(frames)
            step(k, t_s)
        return activate

    def start(self, t0_ns: int) -> None:
        pass

    def begin_tick(self, k: int) -> None:
        """Tick k's time; the frames of tick k-1 reach their receivers."""
        self.channel.deliver(k * self.tick_ns)

    def finish(self, n_ticks: int) -> None:
        self.channel.deliver(n_ticks * self.tick_ns)  # the last tick's frames reach the bus (and the logs)
        self.channel.finish_model()

    def stop(self) -> None:
        pass

    def timing(self, duration_s: float, wall_s: float, reports: dict) -> dict:
        rejected = sum(h.stats.rejected for h in self.hosts)
        bus = {} if self.bus_model is None else self._bus_report(duration_s)
        return bus | reports | {
            "frames": self.channel.frames,
            "frames_rejected": rejected,
            "counter_gaps": sum(h.stats.counter_gaps for h in self.hosts),
            "tick_ms": self.tick_ns / 1e6,
            "wall_s": round(wall_s, 3),
            "realtime_factor": round(duration_s / wall_s, 1) if wall_s > 0 else None,
        }

    def _bus_report(self, duration_s: float) -> dict:
        """``bus_model`` (load, late frames, latency per message) and ``bus_overloaded``: the load above 100 %,
        the frames queue without bound (their latency grows with the run)."""
        model = self.bus_model
        assert model is not None
        load_pct = model.load_pct(round(duration_s * 1e9))
        names = {m.frame_id: m.name for m in self.network.by_name.values()}
        latency = {names.get(fid, hex(fid)): {"mean_ms": round(st.mean_ns / 1e6, 4), "max_ms": round(st.max_ns / 1e6, 4)}
                   for (fid, _), st in sorted(model.latencies.items())}
        return {"bus_model": {"bitrate_bps": model.bitrate_bps, "bus_load_pct": round(load_pct, 2),
                              "frames_late": self.channel.frames_late, "latency": latency},
                "bus_overloaded": load_pct > 100.0}

    def close(self) -> None:
        for h in self.hosts:
            h.bus.shutdown()


class _PacingClock(WallClock):
    #: one process, one loop: spinning the last 0.2 ms costs little and halves the error
    SPIN_NS = 200_000


class PacedLockstepTransport(LockstepTransport):
    """The lockstep transport paced by the wall clock: virtual time ``t`` (ns) is due at the absolute
    wall deadline ``t0 + t/speed`` (sleep, then spin the last ``SPIN_NS``). The frames are those of an
    unpaced run; only when they happen changes. Asks for SCHED_FIFO and holds the GC during the run."""

    def __init__(self, network: Network, ecus: Sequence[Ecu], speed: float) -> None:
        """``speed``: real-time factor (> 0; 1.0 is real time)."""
        super().__init__(network, ecus)
        self.begin_phase = self._paced_phase
        self.speed = speed
        self.wall_clock = _PacingClock()
        self.t0_ns = 0
        self.scheduler: str | None = None
        self._gc_was_enabled = False

    def due_ns(self, t_ns: int) -> int:
        """The wall-clock deadline of virtual time ``t_ns``."""
        return self.t0_ns + round(t_ns / self.speed)

    def start(self, t0_ns: int) -> None:
        self.t0_ns = t0_ns
        self.scheduler = realtime_priority()
        self._gc_was_enabled = gc.isenabled()
        gc.disable()

    def begin_tick(self, k: int) -> None:
        """Wait for tick k's wall deadline, then as unpaced."""
        self.wall_clock.sleep_until(self.due_ns(k * self.tick_ns))
        super().begin_tick(k)

    def _paced_phase(self, t_ns: int) -> None:
        """Wait for the group's wall deadline, then as unpaced."""
        self.wall_clock.sleep_until(self.due_ns(t_ns))
        self.channel.deliver(t_ns)

    def stop(self) -> None:
        normal_priority()
        if self._gc_was_enabled:
            gc.enable()


class LockstepRun(Run):
    """A set of ECUs on one lockstep channel, ready to run for a duration."""

    def __init__(self, network: Network, ecus: Sequence[Ecu], save_interval: int = 1,
                 bitrate_bps: int | None = None, faults: FaultInjector | None = None) -> None:
        """See :class:`LockstepTransport`."""
        self.lockstep = LockstepTransport(network, ecus, bitrate_bps, faults)
        super().__init__(self.lockstep, save_interval)  # type: ignore[arg-type]

    @property
    def hosts(self) -> list[EcuHost]:
        return self.lockstep.hosts

    @property
    def channel(self) -> LockstepChannel:
        return self.lockstep.channel

    @property
    def clock(self) -> VirtualClock:
        return self.lockstep.clock
