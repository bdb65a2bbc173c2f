"""The network: every message of the DBC compiled once, indexed by name and id.

This module and :mod:`hil.codec` are the only door to the DBC: everything else
reads a message's layout, raw bounds, value names and attributes from
:class:`CompiledMessage` and :class:`SignalInfo`, never from cantools.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hil.codec import Codec, compile_codec, field_limits, undecodable_reason
from hil.dbc import load_dbc
from hil.e2e import COUNTER_MASK, crc8_j1850
from hil.errors import DbcError
from hil.phases import node_phases
from hil.runtime.schedule import to_ns

#: the Vector signal attribute (ms) that gives a receiver's timeout of a message
TIMEOUT_ATTRIBUTE = "GenSigTimeoutTime"
#: a message's timeout without the attribute, in cycle times
TIMEOUT_CYCLES = 3


@dataclass(frozen=True)
class SignalInfo:
    """One signal's layout and scaling: physical = raw * scale + offset."""

    name: str
    start: int  # bit, as the DBC numbers it
    length: int  # bits
    is_signed: bool
    scale: float
    offset: float
    minimum: float | None  # physical, from the DBC (None: not given)
    maximum: float | None
    unit: str
    choices: Mapping[int, str]  # raw value -> name (the DBC value table)
    attributes: Mapping[str, Any]  # the signal's DBC attributes (BA_ SG_)

    @property
    def field_raw(self) -> tuple[int, int]:
        """The lowest and highest raw value the bit field holds."""
        return field_limits(self.length, self.is_signed)

    @property
    def physical_range(self) -> tuple[float, float]:
        """The DBC's minimum and maximum, each defaulting to the field's extreme."""
        lo, hi = sorted(r * self.scale + self.offset for r in self.field_raw)
        return (lo if self.minimum is None else self.minimum, hi if self.maximum is None else self.maximum)

    def to_raw(self, value: float) -> int:
        """The raw integer that encodes physical ``value`` (rounded, not saturated)."""
        return round((value - self.offset) / self.scale)


def _signal_info(s) -> SignalInfo:
    attributes = {k: a.value for k, a in (s.dbc.attributes.items() if s.dbc else ())}
    return SignalInfo(s.name, s.start, s.length, s.is_signed, s.scale, s.offset, s.minimum, s.maximum,
                      s.unit or "", {int(k): str(v) for k, v in (s.choices or {}).items()}, attributes)


@dataclass(frozen=True)
class CompiledMessage:
    """One message of the network, ready for the frame path."""

    frame_id: int
    name: str
    length: int
    is_extended_id: bool
    is_fd: bool  # a CAN FD frame by the DBC (VFrameFormat)
    cycle_time_ns: int | None
    senders: tuple[str, ...]
    receivers: frozenset[str]
    signals: tuple[str, ...]  # data signals, counter and CRC excluded
    start_values: Mapping[str, float]
    codec: Codec
    signal_info: Mapping[str, SignalInfo]  # every signal, counter and CRC included, in DBC order
    attributes: Mapping[str, Any]  # the message's DBC attributes (BA_ BO_), e.g. GenMsgCycleTime
    _db_message: Any = field(repr=False, compare=False)

    @property
    def timeout_ns(self) -> int | None:
        """How long a receiver acts on this message's last valid frame (ns): the smallest
        ``GenSigTimeoutTime`` (ms) its data signals give, else :data:`TIMEOUT_CYCLES` cycle times
        (None: a message without a cycle time and no attribute)."""
        given = [info.attributes.get(TIMEOUT_ATTRIBUTE) for name, info in self.signal_info.items()
                 if name in self.signals]
        given_ms = [int(v) for v in given if v]
        if given_ms:
            return min(given_ms) * 1_000_000
        return None if self.cycle_time_ns is None else TIMEOUT_CYCLES * self.cycle_time_ns

    def ranged_signals(self) -> tuple[tuple[str, float, float], ...]:
        """``(signal, minimum, maximum)`` of every data signal whose DBC range is narrower than its bit
        field's: the values a receiver can tell are out of range."""
        out = []
        for name in self.signals:
            info = self.signal_info[name]
            lo, hi = info.physical_range
            field_lo, field_hi = sorted(r * info.scale + info.offset for r in info.field_raw)
            if lo > field_lo or hi < field_hi:
                out.append((name, lo, hi))
        return tuple(out)

    @property
    def has_e2e(self) -> bool:
        return self.codec.layout.counter_signal is not None and self.codec.layout.crc_signal is not None

    def counter_of(self, data: bytes) -> int | None:
        """The alive counter a payload carries, without any check (None: the message has none)."""
        name = self.codec.layout.counter_signal
        if name is None:
            return None
        return (int.from_bytes(bytes(data), "little") >> self.signal_info[name].start) & COUNTER_MASK

    def raw_values(self, data: bytes) -> dict[str, int]:
        """Every signal's raw integer in a payload, unchecked (counter and CRC included)."""
        return self._db_message.decode(bytes(data), decode_choices=False, scaling=False)

    def physical_values(self, data: bytes) -> dict[str, float]:
        """The data signals' physical values, without the length, CRC or counter checks; {} if the
        payload cannot be decoded at all."""
        try:
            decoded = self._db_message.decode(bytes(data), decode_choices=False, scaling=True)
        except Exception:  # cantools raises many types for a payload it cannot read
            return {}
        return {k: v for k, v in decoded.items() if k in self.signals}

    @property
    def multiplexers(self) -> tuple[str, ...]:
        """The names of its multiplexer signals (none for a message that is not multiplexed)."""
        return tuple(s.name for s in self._db_message.signals if s.is_multiplexer)

    def undecodable_reason(self, data: bytes) -> str:
        """Why cantools cannot decode ``data`` (after the codec returned ``UNDECODABLE``)."""
        return undecodable_reason(self._db_message, bytes(data))

    def rewrite(self, data: bytes, raw: Mapping[str, int]) -> bytes:
        """``data`` with the named signals' raw values replaced and the CRC made valid again."""
        values = {**self.raw_values(data), **raw}
        out = bytearray(self._db_message.encode(values, scaling=False, strict=False))
        crc = self.codec.layout.crc_byte
        if crc is not None:
            out[crc] = crc8_j1850(out[:crc] + out[crc + 1:])
        return bytes(out)


def _compile_message(m) -> CompiledMessage:
    codec = compile_codec(m)
    e2e = {codec.layout.counter_signal, codec.layout.crc_signal}
    data = [s for s in m.signals if s.name not in e2e]
    receivers = frozenset(r for s in m.signals for r in s.receivers)
    return CompiledMessage(
        frame_id=m.frame_id, name=m.name, length=m.length, is_extended_id=m.is_extended_frame, is_fd=bool(m.is_fd),
        cycle_time_ns=to_ns(m.cycle_time / 1000) if m.cycle_time else None,
        senders=tuple(m.senders), receivers=receivers,
        signals=tuple(s.name for s in data),
        start_values={s.name: (s.raw_initial or 0) * s.scale + s.offset for s in data},
        codec=codec, signal_info={s.name: _signal_info(s) for s in m.signals},
        attributes={k: a.value for k, a in (m.dbc.attributes.items() if m.dbc else ())}, _db_message=m)


class Network:
    """Nodes and compiled messages of one DBC. The frame path never touches the parser."""

    def __init__(self, path: str | Path, db) -> None:
        """``db``: the cantools database of ``path`` (as :func:`hil.dbc.load_dbc` gives it)."""
        self.path = Path(path)
        self.nodes = tuple(n.name for n in db.nodes)
        try:
            compiled = [_compile_message(m) for m in db.messages]
        except ValueError as exc:
            raise DbcError(f"{self.path}: {exc}") from None
        self.by_name: dict[str, CompiledMessage] = {m.name: m for m in compiled}
        self.by_id: dict[int, CompiledMessage] = {m.frame_id: m for m in compiled}
        #: by id and extended flag: a standard and an extended frame of one number are two messages
        self.by_key: dict[tuple[int, bool], CompiledMessage] = {(m.frame_id, m.is_extended_id): m for m in compiled}
        #: every node's phase in ns: when within its period it is activated (:mod:`hil.phases`)
        self.phases: dict[str, int] = node_phases(self.path, self.nodes, compiled)

    @classmethod
    def from_file(cls, path: str | Path) -> Network:
        return cls(path, load_dbc(path))

    @property
    def messages(self) -> tuple[CompiledMessage, ...]:
        """Every message, in DBC order."""
        return tuple(self.by_name.values())

    def signal(self, message: str, signal: str) -> SignalInfo:
        """One signal of one message (DbcError naming what is missing)."""
        info = self.message(message).signal_info.get(signal)
        if info is None:
            raise DbcError(f"{self.path}: message {message} has no signal {signal!r}")
        return info

    def lookup(self, frame_id: int, extended: bool) -> CompiledMessage | None:
        """The message of a frame on the bus: its id and its extended flag both match (None: not in the DBC)."""
        return self.by_key.get((frame_id, extended))

    def message(self, name: str) -> CompiledMessage:
        try:
            return self.by_name[name]
        except KeyError:
            raise DbcError(f"{self.path}: no message {name!r} in the DBC") from None

    def require(self, node: str, tx: Mapping[str, Iterable[str]], rx: Mapping[str, Iterable[str]]) -> None:
        """Check that ``node`` exists, sends its TX messages and that every signal it uses is defined."""
        if node not in self.nodes:
            raise DbcError(f"{self.path}: node {node!r} is not in the DBC (nodes: {', '.join(self.nodes)})")
        for direction, wanted in (("sends", tx), ("receives", rx)):
            for name, signals in wanted.items():
                msg = self.by_name.get(name)
                if msg is None:
                    raise DbcError(f"{self.path}: node {node} {direction} message {name!r}, "
                                   f"which the DBC does not define")
                if direction == "sends" and node not in msg.senders:
                    raise DbcError(f"{self.path}: message {name} is not sent by {node} in the DBC "
                                   f"(senders: {', '.join(msg.senders) or 'none'})")
                if direction == "sends" and msg.cycle_time_ns is None:
                    raise DbcError(f"{self.path}: message {name} sent by {node} has no GenMsgCycleTime")
                missing = [s for s in signals if s not in msg.signals]
                if missing:
                    raise DbcError(f"{self.path}: message {name} lacks signal(s) {', '.join(missing)} "
                                   f"that {node} uses")
