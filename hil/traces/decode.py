"""Frames → physical signal values with the network's codecs, flagging end-to-end faults.

Per message the checks are a receiver's (:mod:`hil.frame_check`): a repeated
counter is ``stale``, a jump ``gap N`` (N frames missing); a payload whose CRC-8
does not match is ``crc`` (its values are still shown, decoded without the
check; like a receiver, the decoder drops its counter, so the next frame shows
``gap 1``), a wrong length ``length``, a payload cantools cannot decode (a
multiplexer value the DBC does not list) ``undecoded: why``. Frames whose id (and
extended flag) the DBC does not define are counted, not decoded; error frames,
remote frames and FD frames of a classical message are returned with their
``kind``, undecoded, and counted by kind (:meth:`hil.frame_check.FrameChecker.lookup`).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from fnmatch import fnmatchcase

import can

from hil.e2e import NO_COUNTER
from hil.frame_check import (CRC_ERROR, ERROR_FRAME, FD_FRAME, LENGTH_ERROR, REMOTE_FRAME, STALE, UNDECODED,
                             UNKNOWN_ID, FrameChecker)
from hil.network import CompiledMessage, Network


@dataclass
class Decoded:
    t_s: float
    frame_id: int
    message: str  # "" for an error frame or a remote frame of no DBC message
    values: dict[str, float]
    counter: int | None
    fault: str | None
    kind: str | None = None  # ERROR_FRAME, REMOTE_FRAME, FD_FRAME (not decoded), None for a data frame
    extended: bool = False
    dlc: int = 0

    def label(self) -> str:
        """What a frame that was not decoded is: ``remote frame, DLC 8``, ``FD frame, DLC 64`` ..."""
        if self.kind == ERROR_FRAME:
            return ERROR_FRAME
        what = f"{self.kind}, DLC {self.dlc}"
        if self.kind == FD_FRAME:
            return f"{what} ({self.message} is a classical frame in the DBC)"
        return what


@dataclass
class DecodeStats:
    frames: int = 0
    decoded: int = 0
    faults: Counter = field(default_factory=Counter)      # (message, kind) -> frames
    unknown_ids: Counter = field(default_factory=Counter)  # frame id -> frames
    kinds: Counter = field(default_factory=Counter)        # ERROR_FRAME, REMOTE_FRAME, FD_FRAME -> frames

    def summary(self) -> str:
        parts = [f"{self.frames} frames", f"{self.decoded} decoded"]
        n_faults = sum(self.faults.values())
        parts.append(f"{n_faults} counter/CRC faults" + (
            " (" + ", ".join(f"{m} {k} ×{n}" for (m, k), n in sorted(self.faults.items())) + ")" if n_faults else ""))
        parts += [f"{n} {kind}s" for kind, n in sorted(self.kinds.items())]
        return "; ".join(parts)

    def unknown_warning(self) -> str | None:
        if not self.unknown_ids:
            return None
        shown = ", ".join(f"0x{i:X} ×{n}" for i, n in sorted(self.unknown_ids.items())[:8])
        more = ", ..." if len(self.unknown_ids) > 8 else ""
        return (f"{sum(self.unknown_ids.values())} frames with ids not in the DBC, not decoded "
                f"({shown}{more})")


class FrameDecoder:
    """Decodes frame after frame, checking each message as one receiver does (``checker``)."""

    def __init__(self, network: Network) -> None:
        self.network = network
        self.stats = DecodeStats()
        self.checker = FrameChecker(network)

    def decode(self, msg: can.Message) -> Decoded | None:
        """The frame's values and fault, or None for an id not in the DBC (id and extended flag). Error,
        remote and mismatched FD frames come back undecoded, with their ``kind``, and are no message's fault."""
        self.stats.frames += 1
        kind, check = self.checker.lookup(msg)
        if kind == UNKNOWN_ID:
            self.stats.unknown_ids[msg.arbitration_id] += 1
            return None
        if kind is not None:
            self.stats.kinds[kind] += 1
            return Decoded(msg.timestamp, msg.arbitration_id, check.message.name if check else "", {}, None, None,
                           kind, msg.is_extended_id, msg.dlc)
        assert check is not None
        compiled = check.message
        data = bytes(msg.data)
        values: dict[str, float] = {}
        verdict = check.check(data, values)
        fault, counter = None, None
        if verdict == LENGTH_ERROR:
            fault = "length"
        elif verdict == UNDECODED:
            fault = f"undecoded: {compiled.undecodable_reason(data)}"
            values = {}
        elif verdict == CRC_ERROR:
            fault = "crc"
            values = self._unchecked(compiled, data)
        else:
            counter = None if check.counter == NO_COUNTER else check.counter
            if verdict == STALE:
                fault = "stale"
            elif verdict:
                fault = f"gap {verdict}"
        if fault is not None:
            self.stats.faults[(compiled.name, fault.split()[0].rstrip(":"))] += 1
        if verdict != UNDECODED:
            self.stats.decoded += 1
        return Decoded(msg.timestamp, compiled.frame_id, compiled.name, values, counter, fault, None,
                       msg.is_extended_id, msg.dlc)

    def _unchecked(self, compiled: CompiledMessage, data: bytes) -> dict[str, float]:
        return compiled.physical_values(data)


def signal_filter(pattern: str | None):
    """``match(message, signal) -> bool`` for comma-separated globs on ``Signal`` or ``Message.Signal``."""
    if not pattern:
        return lambda message, signal: True
    globs = [p.strip() for p in pattern.split(",") if p.strip()]
    return lambda message, signal: any(fnmatchcase(signal, g) or fnmatchcase(f"{message}.{signal}", g)
                                       for g in globs)


def units(network: Network) -> dict[tuple[str, str], str]:
    return {(m.name, s.name): s.unit for m in network.messages for s in m.signal_info.values()}


def value_names(network: Network) -> dict[tuple[str, str], dict[int, str]]:
    """``(message, signal) -> {raw value: name}`` for every signal with a DBC value table."""
    return {(m.name, s.name): dict(s.choices) for m in network.messages for s in m.signal_info.values() if s.choices}


def matching_signals(network: Network, pattern: str | None) -> list[tuple[str, str]]:
    """The ``(message, signal)`` pairs of the DBC that ``pattern`` (``signal_filter``) selects."""
    wanted = signal_filter(pattern)
    return [(m.name, s) for m in network.messages for s in m.signal_info if wanted(m.name, s)]
