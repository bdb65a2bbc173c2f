"""candump ``-L`` log format: ``(seconds.micros) can0 ID#DATA`` per line (``ID#R`` remote,
``ID##FDATA`` CAN FD, error frames with ``CAN_ERR_FLAG`` in the identifier, as can-utils writes them).

Written from the frame's timestamp (virtual time in lockstep), so two equal
runs give byte-identical files. The format has no header. Readable by
can-utils (``log2asc``), ``cantools decode`` and python-can's
``CanutilsLogReader``; python-can's own writer appends `` R``/`` T`` to every
line, which cantools does not read, so we write our own.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TextIO

import can

from hil.traces.base import BlockWriter, TraceError, TraceHeader


class CandumpWriter(BlockWriter):
    suffix = ".log"

    def __init__(self, path: str | Path, header: TraceHeader | None = None, channel: str = "can0") -> None:
        super().__init__(path, header)
        self.channel = channel
        self._prefix: dict[tuple[int, bool], str] = {}  # (frame id, extended) -> ") can0 ID#"
        self._file = open(self.path, "w", encoding="ascii", buffering=1 << 16)

    def write(self, msg: can.Message) -> None:
        if msg.is_error_frame or msg.is_remote_frame or msg.is_fd:
            us = round(msg.timestamp * 1e6)
            self._file.write(f"({us // 1_000_000}.{us % 1_000_000:06d}) {self.channel} {frame_text(msg)}\n")
            return
        self._line(msg.timestamp, msg.arbitration_id, msg.is_extended_id, msg.data)

    def on_frame(self, timestamp_s: float, frame_id: int, is_extended_id: bool, data: bytes) -> None:
        """:meth:`on_message_received` of a frame's fields: the same line, no ``can.Message``."""
        self._line(self._monotone(timestamp_s), frame_id, is_extended_id, data)
        self._written()

    def _line(self, timestamp_s: float, frame_id: int, is_extended_id: bool, data: bytes) -> None:
        prefix = self._prefix.get((frame_id, is_extended_id))
        if prefix is None:
            ident = f"{frame_id:08X}" if is_extended_id else f"{frame_id:03X}"
            prefix = self._prefix[frame_id, is_extended_id] = f") {self.channel} {ident}#"
        us = round(timestamp_s * 1e6)
        self._file.write(f"({us // 1_000_000}.{us % 1_000_000:06d}{prefix}{data.hex().upper()}\n")

    def flush_block(self) -> None:
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()


#: can-utils' error-frame flag in the identifier (linux/can.h ``CAN_ERR_FLAG``), and the bits it keeps
CAN_ERR_FLAG, CAN_ERR_MASK = 0x20000000, 0x1FFFFFFF
#: CAN FD flags nibble after ``##`` (linux/can.h): bit rate switch, error state indicator
CANFD_BRS, CANFD_ESI = 0x1, 0x2
#: the payload lengths a CAN FD frame may have
FD_LENGTHS = frozenset((*range(9), 12, 16, 20, 24, 32, 48, 64))


def frame_text(msg: can.Message) -> str:
    """``ID#DATA`` as can-utils writes a frame: ``ID#R[len]`` remote, ``ID##F DATA`` CAN FD (F: the
    flags nibble), an error frame's class in an identifier with ``CAN_ERR_FLAG``."""
    data = bytes(msg.data).hex().upper()
    if msg.is_error_frame:
        return f"{CAN_ERR_FLAG | (msg.arbitration_id & CAN_ERR_MASK):08X}#{data}"
    ident = f"{msg.arbitration_id:08X}" if msg.is_extended_id else f"{msg.arbitration_id:03X}"
    if msg.is_remote_frame:
        return f"{ident}#R{msg.dlc if msg.dlc else ''}"
    if msg.is_fd:
        flags = (CANFD_BRS if msg.bitrate_switch else 0) | (CANFD_ESI if msg.error_state_indicator else 0)
        return f"{ident}##{flags:X}{data}"
    return f"{ident}#{data}"


#: ``(1.000000) can0 123#0011`` (candump -L; ``123#R``, ``123#R8`` remote, ``123##1DATA`` CAN FD) or
#: ``(1.000000) can0 123 [2] 00 11`` / ``can0 123 [2] 00 11``
_LOG = re.compile(r"\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]{1,8})(#R\d{0,2}|##[0-9A-Fa-f](?:[0-9A-Fa-f]{2})*"
                  r"|#(?:[0-9A-Fa-f]{2})*)(?:\s+[RT])?$")
_DUMP = re.compile(r"(?:\((\d+\.\d+)\)\s+)?(\S+)\s+([0-9A-Fa-f]{1,8})\s+\[(\d)\]\s*((?:[0-9A-Fa-f]{2}\s*)*)$")


def parse_line(line: str) -> can.Message | None:
    """One candump line as a frame, or None if it is not one."""
    m = _LOG.match(line)
    if m:
        return _log_frame(*m.groups())
    m = _DUMP.match(line)
    if m:
        stamp, channel, ident, dlc, data = m.groups()
        payload = bytes.fromhex(data)
        if len(payload) != int(dlc):
            return None
        return can.Message(timestamp=float(stamp) if stamp else 0.0, channel=channel, arbitration_id=int(ident, 16),
                           is_extended_id=len(ident) > 3, data=payload, check=False)
    return None


def _log_frame(stamp: str, channel: str, ident: str, body: str) -> can.Message | None:
    """A ``candump -L`` line's frame from its fields (``body`` from the first ``#``)."""
    frame_id, extended = int(ident, 16), len(ident) > 3
    common = {"timestamp": float(stamp), "channel": channel, "check": False}
    if extended and frame_id & CAN_ERR_FLAG:
        return can.Message(arbitration_id=frame_id & CAN_ERR_MASK, is_extended_id=False, is_error_frame=True,
                           data=bytes.fromhex(body[1:]), **common)
    if frame_id > (CAN_ERR_MASK if extended else 0x7FF):
        return None
    if body.startswith("#R"):
        dlc = int(body[2:]) if len(body) > 2 else 0
        return None if dlc > 8 else can.Message(arbitration_id=frame_id, is_extended_id=extended,
                                                 is_remote_frame=True, dlc=dlc, **common)
    if body.startswith("##"):
        flags, payload = int(body[2], 16), bytes.fromhex(body[3:])
        if len(payload) not in FD_LENGTHS:
            return None
        return can.Message(arbitration_id=frame_id, is_extended_id=extended, is_fd=True, data=payload,
                           bitrate_switch=bool(flags & CANFD_BRS), error_state_indicator=bool(flags & CANFD_ESI),
                           **common)
    payload = bytes.fromhex(body[1:])
    return None if len(payload) > 8 else can.Message(arbitration_id=frame_id, is_extended_id=extended,
                                                     data=payload, **common)


def read_candump(name: str, file: TextIO) -> Iterator[tuple[int, can.Message]]:
    """``(line number, frame)`` of a candump text stream; a bad line is a TraceError naming it."""
    for number, raw in enumerate(file, 1):
        line = raw.strip()
        if not line:
            continue
        msg = parse_line(line)
        if msg is None and not raw.endswith("\n"):
            raise TraceError(f"{name}: line {number}: truncated (the file ends inside a frame): {line[:60]!r}")
        if msg is None:
            raise TraceError(f"{name}: line {number}: not a candump frame: {line[:60]!r}")
        yield number, msg


def open_stdin() -> TextIO:
    return sys.stdin
