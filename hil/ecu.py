"""The ECU contract and the host that connects one ECU to a bus.

An ECU is a DBC node with a period and ``step(t_s, rx) -> tx`` in physical
signal values: ``rx`` maps each message it receives to its latest accepted
values (DBC start values until the first frame), ``tx`` maps messages it
sends to their values. The host does the rest: it packs, counts, CRCs and
sends the due messages, and receives, checks and decodes.

Optional, for an ECU that monitors its inputs (an HVSC with timeouts and E2E
checks): a method ``attach_rx_status(status)``. The host calls it once, when it
takes the ECU, with a mapping ``{message: {field: number}}`` over the ECU's
``rx`` messages, and keeps those dicts current before every ``step``:

- ``cycle_s``: the message's DBC cycle time (0.0 when it has none);
- ``last_s``: the ``t_s`` of the step at which a new frame of it was last
  accepted (0.0, the start of the run, until the first one);
- ``accepted``, ``crc_errors``, ``length_errors``, ``stale_counter``,
  ``counter_gaps``: counts since the start of the run (the ``RxStats``
  reasons, per message).

So the ECU knows each input's age (``t_s - last_s``) and its E2E errors while
still seeing only plain numbers. ECUs without the method cost nothing extra.
Runtimes without frames (``--no-bus``) never call it: the ECU must then
treat its inputs as fresh.

Optional, for a plant ECU that acts on commands: ``command_reactions``, a mapping
``{message: ecus.supervision.Reaction}``. The host then supervises those messages
(:mod:`hil.supervision`): while one is not fresh and valid, the ECU reads its
reaction's values instead, and the host notes the episode (``reactions``).

In real time the host also watches its own messages on the bus (``sent``, :mod:`hil.own_frames`):
frames of them that this process did not send are another sender's (``own.report()``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import can

from hil.e2e import NEXT_COUNTER
from hil.errors import DbcError
from hil.frame_check import REJECTIONS, STATUS_FIELDS, FrameChecker
from hil.network import Network
from hil.own_frames import OwnWatch, SentLog
from hil.runtime.schedule import every_ticks, tick_ns, to_ns
from hil.supervision import CommandSupervisor, PlantReaction

Signals = Mapping[str, float]
Connect = Callable[[str, "frozenset[int] | None"], can.BusABC]  # rx_ids None: every frame


@runtime_checkable
class Ecu(Protocol):
    node: str
    period_s: float
    #: messages sent, with the signals set; messages received, with the signals read
    tx: Mapping[str, tuple[str, ...]]
    rx: Mapping[str, tuple[str, ...]]

    def step(self, t_s: float, rx: Mapping[str, Signals]) -> Mapping[str, Signals]: ...


@dataclass
class RxStats:
    """What one receiver saw: accepted frames and the reasons for the rest."""

    accepted: int = 0
    crc_errors: int = 0
    length_errors: int = 0
    stale_counter: int = 0
    counter_gaps: int = 0  # frames missing between two accepted counters
    out_of_range: int = 0  # a value outside its DBC range (a plant ECU's commands)
    undecoded: int = 0  # a payload cantools cannot decode

    @property
    def rejected(self) -> int:
        return self.crc_errors + self.length_errors + self.stale_counter + self.out_of_range + self.undecoded


#: the per-message fields of ``attach_rx_status`` (see the module docstring)
RX_STATUS_FIELDS = STATUS_FIELDS


@dataclass
class TxSlot:
    """One message a node sends: its latest values and its period in ticks."""

    name: str
    frame_id: int
    extended: bool
    every: int
    encode: Callable[..., bytes]
    values: Mapping[str, float] = field(default_factory=dict)
    counter: int = 0


#: a send schedule precomputes the due slots of each tick phase up to this many ticks (else it filters)
MAX_PHASES = 10_000


class TxSchedule:
    """Send what is due: each ``tx`` message at its DBC cycle time, from the node's phase on, with the
    latest values the ECU gave.

    The node is due at ticks k with ``(k - phase_ticks) % every == 0``, ``offset_ns`` into the tick
    (its phase, :mod:`hil.phases`, is ``phase_ticks * tick + offset_ns``). The host encodes the due
    slots into frames; the direct transport hands their values over."""

    def __init__(self, ecu: Ecu, network: Network, tick_ns: int) -> None:
        period_ns = to_ns(ecu.period_s)
        self.every = every_ticks(period_ns, tick_ns)
        phase_ns = network.phases.get(ecu.node, 0)
        if phase_ns >= period_ns:
            raise DbcError(f"{network.path}: node {ecu.node}'s phase {phase_ns / 1e6:g} ms is not below its "
                           f"period {period_ns / 1e6:g} ms")
        self.phase_ticks, self.offset_ns = divmod(phase_ns, tick_ns)
        self.slots: list[TxSlot] = []
        for m in (network.message(n) for n in ecu.tx):
            assert m.cycle_time_ns is not None
            if m.cycle_time_ns % period_ns:
                raise DbcError(f"{network.path}: message {m.name} has a cycle time of {m.cycle_time_ns / 1e6:g} ms, "
                               f"not a multiple of node {ecu.node}'s period {ecu.period_s * 1e3:g} ms")
            self.slots.append(TxSlot(m.name, m.frame_id, m.is_extended_id, every_ticks(m.cycle_time_ns, tick_ns),
                                     m.codec.encode))
        self._named = [(s, s.name) for s in self.slots]
        self._n_phases = math.lcm(*(s.every for s in self.slots)) if self.slots else 1
        if self._n_phases > MAX_PHASES:
            self._phases = None
        else:
            self._phases = [tuple(s for s in self.slots if p % s.every == 0) for p in range(self._n_phases)]

    def sends(self, slot: TxSlot, tick: int) -> bool:
        """Whether ``slot`` is due at ``tick``."""
        return (tick - self.phase_ticks) % slot.every == 0

    def due(self, out: Mapping[str, Signals], tick: int) -> Sequence[TxSlot]:
        """Keep the latest values of ``out`` (a message the ECU left out keeps its last) and return the
        slots due at ``tick``, in ``tx`` order."""
        get = out.get
        for slot, name in self._named:
            values = get(name)
            if values is not None:
                slot.values = values
        if self._phases is not None:
            return self._phases[(tick - self.phase_ticks) % self._n_phases]
        return [s for s in self.slots if self.sends(s, tick)]


class EcuHost:
    """One ECU on one bus endpoint, stepped by a runtime on a tick grid."""

    def __init__(self, ecu: Ecu, network: Network, connect: Connect, tick_ns: int,
                 sent: SentLog | None = None) -> None:
        """``connect(node, rx_ids)`` opens the node's bus with its acceptance filter. ``sent``: the log
        of every frame this process sends; the host then also takes the frames of its own messages, and
        notes another sender's (``own``, :mod:`hil.own_frames`)."""
        network.require(ecu.node, ecu.tx, ecu.rx)
        self.ecu = ecu
        self.node = ecu.node
        self.rx_state: dict[str, dict[str, float]] = {}
        reactions = getattr(ecu, "command_reactions", None) or {}
        self.checker = FrameChecker(network, ecu.rx, ranged=reactions)
        for name, check in self.checker.by_name.items():
            self.rx_state[name] = dict(check.message.start_values)
        self.supervisor = CommandSupervisor(ecu.node, network, self.checker, reactions, self.rx_state) \
            if reactions else None
        self._rx: dict[int, tuple] = {}  # frame id -> (check, scratch, values the frames update)
        for name, check in self.checker.by_name.items():
            command = self.supervisor.command(name) if self.supervisor and name in reactions else None
            self._rx[check.message.frame_id] = (check.check, {}, self.rx_state[name]) if command is None else \
                (command.receive, {}, command.latest)
        attach = getattr(ecu, "attach_rx_status", None)
        self.rx_status: dict[str, dict[str, float]] | None = None
        if attach is not None:
            self.rx_status = {name: check.status for name, check in self.checker.by_name.items()}
        self.tx = TxSchedule(ecu, network, tick_ns)
        self.every, self.phase_ticks, self.offset_ns = self.tx.every, self.tx.phase_ticks, self.tx.offset_ns
        self.own = None if sent is None else OwnWatch(self.node, sent)
        if self.own is not None:
            for slot in self.tx.slots:
                self._rx[slot.frame_id] = (self.own.check(slot.name, slot.frame_id), {}, {})
        self.rx_ids = frozenset(self._rx)
        self._extended = frozenset(network.by_id[i].frame_id for i in self.rx_ids if network.by_id[i].is_extended_id)
        self.bus = connect(self.node, self.rx_ids)
        # a lockstep endpoint takes frames without a can.Message
        self._send_frame = getattr(self.bus, "send_frame", None) or self._send_message
        if attach is not None:
            attach(self.rx_status)

    @property
    def stats(self) -> RxStats:
        """The receive counts over every message this host receives."""
        total = self.checker.total
        return RxStats(*(total(f) for f in ("accepted", "crc_errors", "length_errors", "stale_counter",
                                            "counter_gaps", "out_of_range", "undecoded")))

    @property
    def reactions(self) -> list[PlantReaction]:
        """The episodes of this ECU reacting to a lost command (:mod:`hil.supervision`)."""
        return self.supervisor.episodes if self.supervisor is not None else []

    def rx_report(self, end_s: float) -> dict[str, dict[str, float]]:
        """Per received message: the frames that reached this host (``frames``), the count of each
        rejection reason and, for a supervised command, its longest silence (``longest_silence_s``,
        from ``silence_from_s``) by ``end_s``."""
        silences = self.supervisor.silences(end_s) if self.supervisor is not None else {}
        out = {}
        for name, check in self.checker.by_name.items():
            status = check.status
            entry = {reason: status[reason] for reason in REJECTIONS.values()}
            entry["frames"] = status["accepted"] + sum(entry.values())
            if name in silences:
                entry["longest_silence_s"], entry["silence_from_s"] = (round(v, 6) for v in silences[name])
            out[name] = entry
        return out

    def receive(self, frames: Iterable[can.Message]) -> None:
        """Check and decode frames (:mod:`hil.frame_check`); accepted values update ``rx_state``. Error
        and remote frames, and a frame whose extended flag is not its message's, are not its messages'."""
        extended = self._extended
        self.receive_frames([(m.arbitration_id, m.data) for m in frames
                             if not (m.is_error_frame or m.is_remote_frame)
                             and m.is_extended_id == (m.arbitration_id in extended)])

    def receive_frames(self, frames: Iterable[tuple]) -> None:
        """:meth:`receive` of tuples that start with ``(frame_id, data)`` (the lockstep channel's frames)."""
        rx = self._rx
        for frame in frames:
            entry = rx.get(frame[0])
            if entry is not None:
                check, scratch, state = entry
                if check(frame[1], scratch) >= 0:
                    state.update(scratch)

    def step(self, tick: int, t_s: float) -> None:
        """Run the ECU's task and send what is due at this tick."""
        if self.rx_status is not None:  # only for an ECU that reads it
            self.checker.stamp(t_s)
        if self.supervisor is not None:
            self.supervisor.update(t_s)
        if self.own is not None:
            self.own.t_s = t_s
        due = self.tx.due(self.ecu.step(t_s, self.rx_state), tick)
        if due:
            send = self._send_frame
            for slot in due:
                data = slot.encode(slot.values, slot.counter)
                slot.counter = NEXT_COUNTER[slot.counter]
                send(slot.frame_id, slot.extended, data)

    def _send_message(self, frame_id: int, extended: bool, data: bytes | bytearray) -> None:
        """Send one frame as a ``can.Message`` (any bus but a lockstep endpoint)."""
        # positional (a third faster than keywords): timestamp, arbitration_id, is_extended_id,
        # is_remote_frame, is_error_frame, channel, dlc (None: from data), data
        self.bus.send(can.Message(0.0, frame_id, extended, False, False, None, None, data))


def common_tick_ns(network: Network, ecus: Sequence[Ecu], extra_periods_ns: Sequence[int] = ()) -> int:
    """Check every ECU against the DBC and return the tick both runtimes step by: the GCD of the
    ECU periods, the cycle times of the messages they send and ``extra_periods_ns``."""
    for ecu in ecus:
        network.require(ecu.node, ecu.tx, ecu.rx)
    periods = [to_ns(e.period_s) for e in ecus] + [network.message(n).cycle_time_ns for e in ecus for n in e.tx]
    return tick_ns(periods + list(extra_periods_ns))  # type: ignore[arg-type]
