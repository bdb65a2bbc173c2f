"""candump ``-L`` log format: ``(seconds.micros) can0 ID#DATA`` per line.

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


#: ``(1.000000) can0 123#0011`` (candump -L) or ``(1.000000) can0 123 [2] 00 11`` / ``can0 123 [2] 00 11``
_LOG = re.compile(r"\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]{1,8})#(R\d?|(?:[0-9A-Fa-f]{2})*)(?:\s+[RT])?$")
_DUMP = re.compile(r"(?:\((\d+\.\d+)\)\s+)?(\S+)\s+([0-9A-Fa-f]{1,8})\s+\[(\d)\]\s*((?:[0-9A-Fa-f]{2}\s*)*)$")


def parse_line(line: str) -> can.Message | None:
    """One candump line as a frame, or None if it is not one."""
    m = _LOG.match(line)
    if m:
        stamp, channel, ident, data = m.groups()
        remote = data.startswith("R")
        payload = b"" if remote else bytes.fromhex(data)
        if len(payload) > 8:
            return None
        return can.Message(timestamp=float(stamp), channel=channel, arbitration_id=int(ident, 16),
                           is_extended_id=len(ident) > 3, is_remote_frame=remote, data=payload, check=False)
    m = _DUMP.match(line)
    if m:
        stamp, channel, ident, dlc, data = m.groups()
        payload = bytes.fromhex(data)
        if len(payload) != int(dlc):
            return None
        return can.Message(timestamp=float(stamp) if stamp else 0.0, channel=channel, arbitration_id=int(ident, 16),
                           is_extended_id=len(ident) > 3, data=payload, check=False)
    return None


def read_candump(name: str, file: TextIO) -> Iterator[tuple[int, can.Message]]:
    """``(line number, frame)`` of a candump text stream; a bad line is a TraceError naming it."""
    for number, raw in enumerate(file, 1):
        line = raw.strip()
        if not line:
            continue
        msg = parse_line(line)
        if not raw.endswith("\n"):
            raise TraceError(f"{name}: line {number}: truncated (the file ends inside a frame): {line[:60]!r}")
        if msg is None:
            raise TraceError(f"{name}: line {number}: not a candump frame: {line[:60]!r}")
        yield number, msg


def open_stdin() -> TextIO:
    return sys.stdin
