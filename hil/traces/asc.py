"""Vector ASCII (``.asc``), written by python-can's ``ASCWriter`` with three of its defects fixed.

python-can 4.6 (1) stamps the ``date`` line with the time the file was opened,
not the start of the trace, so two equal runs differ; (2) writes the
milliseconds of ``date``/``Begin Triggerblock`` unpadded (5 ms as ``.5``);
(3) writes a frame older than the first one with its absolute Unix time. Here
the date is the trace's time origin (the epoch for virtual time), with
``am``/``pm`` as CANoe and can-utils' ``asc2log`` expect, milliseconds padded,
and an older frame is clamped to the start. The run header goes in ``//``
comment lines, which python-can, ``asc2log`` and CANoe skip.
"""

from __future__ import annotations

from datetime import datetime
from pathlib import Path

import can

from hil.traces.base import BlockWriter, TraceHeader


class _ASCWriter(can.ASCWriter):
    FORMAT_DATE = "%a %b %d %I:%M:%S.{} %p %Y"

    def __init__(self, path: Path, header: TraceHeader) -> None:
        super().__init__(path)
        origin = datetime.fromtimestamp(0) if header.time_base == "virtual" else datetime.now()
        self.file.seek(0)
        self.file.truncate()
        self.file.write(f"date {self._format_header_datetime(origin)}\n"
                        "base hex  timestamps absolute\ninternal events logged\n")
        self.file.write("// version 8.0.0\n")
        self.file.writelines(f"// {line}\n" for line in ["powertrain-hil trace", *header.lines()])

    def _format_header_datetime(self, dt: datetime) -> str:
        return dt.strftime(self.FORMAT_DATE.format(f"{dt.microsecond // 1000:03d}"))

    def log_event(self, message: str, timestamp: float | None = None) -> None:
        if self.header_written and timestamp is not None and timestamp < self.started:
            timestamp = self.started
        super().log_event(message, timestamp)


class AscWriter(BlockWriter):
    suffix = ".asc"

    def __init__(self, path: str | Path, header: TraceHeader | None = None) -> None:
        super().__init__(path, header)
        self._inner = _ASCWriter(self.path, self.header)
        self.write = self._inner.on_message_received

    def flush_block(self) -> None:
        self._inner.file.flush()

    def close(self) -> None:
        self._inner.stop()
