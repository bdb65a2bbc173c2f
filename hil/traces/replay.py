"""Play a recorded trace into a device under test and record what it sends.

The DUT is an ECU run in this process on a lockstep channel. Frames of the
other nodes are played at their recorded times; the DUT steps on its own
period from the trace's first frame. As in a lockstep run, a frame recorded
at ``t`` reaches the DUT at its first step after ``t``, so replaying a
lockstep trace into the same ECU reproduces its frames exactly.

The run is the one tick loop (:class:`hil.runtime.loop.Run`) over a lockstep
transport; the player is a tick listener that sends, after the DUT's step, the
recorded frames due before the next tick. ``speed=None`` runs as fast as
possible; ``speed=1.0`` paces the transport by absolute wall deadlines
``t0 + t/speed`` (:class:`~hil.runtime.lockstep.PacedLockstepTransport`) and
records, for every played frame, how late it went out against its recorded time.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import can

from hil.ecu import Ecu
from hil.frame_check import ERROR_FRAME, REMOTE_FRAME
from hil.network import Network
from hil.runtime.lockstep import LockstepTransport, PacedLockstepTransport
from hil.runtime.loop import Run
from hil.runtime.schedule import to_ns

#: a paced replay's tick 0 is this long after the call (ns): time to start up before the first deadline
PACED_LEAD_NS = 50_000_000


@dataclass
class Split:
    """A trace cut into what is played (other nodes) and what the DUT sent in the recording."""

    start_s: float
    stimulus: list[tuple[int, can.Message]]           # (ns since start, frame)
    reference: dict[str, list[tuple[float, bytes]]]  # message -> [(s since start, payload)]
    unknown: int = 0
    not_data: Counter = field(default_factory=Counter)  # error and remote frames, not played


def split_trace(frames: Iterable[can.Message], network: Network, node: str) -> Split:
    """The DUT's recorded frames and the rest, to play; a frame whose id and extended flag no DBC message
    has is ``unknown``, error and remote frames are counted by kind (a real bus has them; no ECU takes
    them as a message's frame)."""
    stimulus, reference, unknown, start = [], {}, 0, None
    not_data: Counter = Counter()
    for msg in frames:
        if start is None:
            start = msg.timestamp
        if msg.is_error_frame or msg.is_remote_frame:
            not_data[ERROR_FRAME if msg.is_error_frame else REMOTE_FRAME] += 1
            continue
        compiled = network.lookup(msg.arbitration_id, msg.is_extended_id)
        if compiled is None:
            unknown += 1
            continue
        t = msg.timestamp - start
        if node in compiled.senders:
            reference.setdefault(compiled.name, []).append((t, bytes(msg.data)))
        else:
            stimulus.append((to_ns(t), msg))
    return Split(start or 0.0, stimulus, reference, unknown, not_data)


@dataclass
class ReplayRun:
    outputs: dict[str, list[tuple[float, bytes]]]
    duration_s: float
    wall_s: float | None = None
    frame_errors_ns: list[int] = field(default_factory=list)
    scheduler: str | None = None
    rx_reports: list[dict] = field(default_factory=list)  # the judges' (see :func:`replay`)
    reactions: list[dict] = field(default_factory=list)


class _Player:
    """A tick listener: after tick k's activations, sends the recorded frames due before tick k+1 (ns),
    each at its recorded wall deadline when the transport is paced (how late it went out is kept)."""

    def __init__(self, transport: LockstepTransport, stimulus: list[tuple[int, can.Message]]) -> None:
        self.bus = transport.channel.connect("PLAYER", frozenset())
        self.stimulus, self.tick_ns, self.next = stimulus, transport.tick_ns, 0
        self.paced = transport if isinstance(transport, PacedLockstepTransport) else None
        self.errors_ns: list[int] = []

    def __call__(self, k: int, t_s: float) -> None:
        stimulus, i, n, send, paced = self.stimulus, self.next, len(self.stimulus), self.bus.send, self.paced
        t_ns = k * self.tick_ns
        end = t_ns + self.tick_ns
        while i < n and stimulus[i][0] < end:
            rec_ns, msg = stimulus[i]
            frame = can.Message(arbitration_id=msg.arbitration_id, is_extended_id=msg.is_extended_id,
                                data=msg.data, check=False)
            if paced is None:
                send(frame)
            else:
                due = paced.due_ns(rec_ns)
                if rec_ns > t_ns:
                    paced.wall_clock.sleep_until(due)
                send(frame)
                self.errors_ns.append(paced.wall_clock.now_ns() - due)
            i += 1
        self.next = i


def replay(ecu: Ecu, network: Network, split: Split, speed: float | None = None,
           judges: Sequence[Ecu] = ()) -> ReplayRun:
    """Run ``ecu`` against the split trace's stimulus; returns what it sent (time since start, payload).
    ``judges`` (:func:`hil.supervision.command_judges`) take what it sends as the plant would: the
    result's ``rx_reports`` and ``reactions`` are theirs, for the DUT verdict (:mod:`hil.dut`)."""
    ecus = [ecu, *judges]
    transport = LockstepTransport(network, ecus) if speed is None else PacedLockstepTransport(network, ecus, speed)
    tick = transport.tick_ns
    names = {network.message(n).frame_id: n for n in ecu.tx}
    outputs: dict[str, list[tuple[float, bytes]]] = {n: [] for n in ecu.tx}
    stimulus = split.stimulus
    last_ns = max([stimulus[-1][0] if stimulus else 0] +
                  [to_ns(r[-1][0]) for r in split.reference.values() if r])
    n_ticks = last_ns // tick + 1
    result = ReplayRun(outputs, n_ticks * tick / 1e9 - tick / 1e9)
    with Run(transport, save_interval=None) as run:
        run.add_listener(lambda m: outputs[names[m.arbitration_id]].append((m.timestamp, bytes(m.data)))
                         if m.arbitration_id in names else None)
        player = _Player(transport, stimulus)
        run.tick_listeners.append(player)
        try:
            t0_ns = None if speed is None else transport.wall_clock.now_ns() + PACED_LEAD_NS
            run.run((n_ticks - 1) * tick / 1e9, t0_ns=t0_ns)
        finally:
            player.bus.shutdown()
    result.frame_errors_ns = player.errors_ns
    result.rx_reports = [h.rx_report(result.duration_s) for h in transport.hosts[1:]]
    result.reactions = [e.to_json() for h in transport.hosts[1:] for e in h.reactions]
    if speed is not None:
        result.wall_s, result.scheduler = run.wall_s, transport.scheduler
    return result
