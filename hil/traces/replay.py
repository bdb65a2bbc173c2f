"""Play a recorded trace into a device under test and record what it sends.

The DUT is an ECU run in this process on a lockstep channel. Frames of the
other nodes are played at their recorded times; the DUT steps on its own
period from the trace's first frame. As in a lockstep run, a frame recorded
at ``t`` reaches the DUT at its first step after ``t``, so replaying a
lockstep trace into the same ECU reproduces its frames exactly.

``speed=None`` runs as fast as possible; ``speed=1.0`` paces by absolute wall
deadlines ``t0 + t/speed`` (sleep, then spin the last ``SPIN_NS``) and records,
for every played frame, how late it went out against its recorded time.
"""

from __future__ import annotations

import gc
from collections.abc import Iterable
from dataclasses import dataclass, field

import can

from hil.buses.lockstep import LockstepChannel
from hil.runtime.clock import VirtualClock, WallClock
from hil.ecu import Ecu, EcuHost, common_tick_ns
from hil.errors import StepError
from hil.network import Network
from hil.runtime.realtime import realtime_priority
from hil.runtime.schedule import to_ns


class _PacingClock(WallClock):
    SPIN_NS = 200_000  # one process, one loop: spinning the last 0.2 ms costs little and halves the error


@dataclass
class Split:
    """A trace cut into what is played (other nodes) and what the DUT sent in the recording."""

    start_s: float
    stimulus: list[tuple[int, can.Message]]           # (ns since start, frame)
    reference: dict[str, list[tuple[float, bytes]]]  # message -> [(s since start, payload)]
    unknown: int = 0


def split_trace(frames: Iterable[can.Message], network: Network, node: str) -> Split:
    dut_ids = {m.frame_id for m in network.by_name.values() if node in m.senders}
    stimulus, reference, unknown, start = [], {}, 0, None
    for msg in frames:
        if start is None:
            start = msg.timestamp
        compiled = network.by_id.get(msg.arbitration_id)
        if compiled is None:
            unknown += 1
            continue
        t = msg.timestamp - start
        if msg.arbitration_id in dut_ids:
            reference.setdefault(compiled.name, []).append((t, bytes(msg.data)))
        else:
            stimulus.append((to_ns(t), msg))
    return Split(start or 0.0, stimulus, reference, unknown)


@dataclass
class ReplayRun:
    outputs: dict[str, list[tuple[float, bytes]]]
    duration_s: float
    wall_s: float | None = None
    frame_errors_ns: list[int] = field(default_factory=list)
    scheduler: str | None = None


def replay(ecu: Ecu, network: Network, split: Split, speed: float | None = None) -> ReplayRun:
    """Run ``ecu`` against the split trace's stimulus; returns what it sent (time since start, payload)."""
    clock = VirtualClock()
    channel = LockstepChannel(clock)
    tick = common_tick_ns(network, [ecu])
    host = EcuHost(ecu, network, channel.connect, tick)
    player = channel.connect("PLAYER", frozenset())
    names = {network.message(n).frame_id: n for n in ecu.tx}
    outputs: dict[str, list[tuple[float, bytes]]] = {n: [] for n in ecu.tx}
    channel.add_tap(lambda m: outputs[names[m.arbitration_id]].append((m.timestamp, bytes(m.data)))
                    if m.arbitration_id in names else None)
    stimulus = split.stimulus
    last_ns = max([stimulus[-1][0] if stimulus else 0] +
                  [to_ns(r[-1][0]) for r in split.reference.values() if r])
    n_ticks = last_ns // tick + 1
    wall = _PacingClock() if speed else None
    errors: list[int] = []
    result = ReplayRun(outputs, n_ticks * tick / 1e9 - tick / 1e9, frame_errors_ns=errors)
    if wall is not None:
        result.scheduler = realtime_priority()
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        t0 = wall.now_ns() + 50_000_000 if wall else 0
        i, n_stim, send = 0, len(stimulus), player.send
        for k in range(n_ticks):
            t_ns = k * tick
            if wall is not None:
                wall.sleep_until(t0 + round(t_ns / speed))
            clock.set_ns(t_ns)
            channel.deliver()
            if k % host.every == 0:
                host.receive(host.bus.drain())
                try:
                    host.step(k, t_ns / 1e9)
                except Exception as exc:
                    raise StepError(t_ns / 1e9, host.node, f"{type(exc).__name__}: {exc}") from exc
            end = t_ns + tick
            while i < n_stim and stimulus[i][0] < end:
                rec_ns, msg = stimulus[i]
                if wall is not None:
                    due = t0 + round(rec_ns / speed)
                    if rec_ns > t_ns:
                        wall.sleep_until(due)
                    send(can.Message(arbitration_id=msg.arbitration_id, is_extended_id=msg.is_extended_id,
                                     data=msg.data, check=False))
                    errors.append(wall.now_ns() - due)
                else:
                    send(can.Message(arbitration_id=msg.arbitration_id, is_extended_id=msg.is_extended_id,
                                     data=msg.data, check=False))
                i += 1
        clock.set_ns(n_ticks * tick)
        channel.deliver()
        if wall is not None:
            result.wall_s = (wall.now_ns() - t0) / 1e9
    finally:
        if gc_was_enabled:
            gc.enable()
        host.bus.shutdown()
        player.shutdown()
    return result
