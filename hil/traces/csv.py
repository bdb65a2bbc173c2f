"""python-can's CSV (``timestamp,arbitration_id,extended,remote,error,dlc,data``, data in base64).

Written by python-can's ``CSVWriter``, which is correct; its reader skips exactly
one header line, so the format has no room for the run header.
"""

from __future__ import annotations

from pathlib import Path

import can

from hil.traces.base import BlockWriter, TraceHeader


class CsvWriter(BlockWriter):
    suffix = ".csv"

    def __init__(self, path: str | Path, header: TraceHeader | None = None) -> None:
        super().__init__(path, header)
        self._inner = can.CSVWriter(self.path)
        self.write = self._inner.on_message_received

    def flush_block(self) -> None:
        self._inner.file.flush()

    def close(self) -> None:
        self._inner.stop()
