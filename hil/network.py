"""The network: every message of the DBC compiled once, indexed by name and id."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from hil.codec import Codec, compile_codec
from hil.dbc import load_dbc
from hil.errors import DbcError
from hil.schedule import to_ns


@dataclass(frozen=True)
class CompiledMessage:
    """One message of the network, ready for the frame path."""

    frame_id: int
    name: str
    length: int
    is_extended_id: bool
    cycle_time_ns: int | None
    senders: tuple[str, ...]
    receivers: frozenset[str]
    signals: tuple[str, ...]  # data signals, counter and CRC excluded
    start_values: Mapping[str, float]
    codec: Codec

    @property
    def has_e2e(self) -> bool:
        return self.codec.layout.counter_signal is not None and self.codec.layout.crc_signal is not None


def _compile_message(m) -> CompiledMessage:
    codec = compile_codec(m)
    e2e = {codec.layout.counter_signal, codec.layout.crc_signal}
    data = [s for s in m.signals if s.name not in e2e]
    receivers = frozenset(r for s in m.signals for r in s.receivers)
    return CompiledMessage(
        frame_id=m.frame_id, name=m.name, length=m.length, is_extended_id=m.is_extended_frame,
        cycle_time_ns=to_ns(m.cycle_time / 1000) if m.cycle_time else None,
        senders=tuple(m.senders), receivers=receivers,
        signals=tuple(s.name for s in data),
        start_values={s.name: (s.raw_initial or 0) * s.scale + s.offset for s in data},
        codec=codec)


class Network:
    """Nodes and compiled messages of one DBC. The frame path never touches the parser."""

    def __init__(self, path: str | Path, db) -> None:
        self.path = Path(path)
        self.db = db
        self.nodes = tuple(n.name for n in db.nodes)
        try:
            compiled = [_compile_message(m) for m in db.messages]
        except ValueError as exc:
            raise DbcError(f"{self.path}: {exc}") from None
        self.by_name: dict[str, CompiledMessage] = {m.name: m for m in compiled}
        self.by_id: dict[int, CompiledMessage] = {m.frame_id: m for m in compiled}

    @classmethod
    def from_file(cls, path: str | Path) -> Network:
        return cls(path, load_dbc(path))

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
