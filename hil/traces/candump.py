"""candump ``-L`` log format: ``(seconds.micros) can0 ID#DATA`` per line.

Written from the frame's timestamp (virtual time in lockstep), so two equal
runs give byte-identical files. Readable by can-utils and by python-can's
``CanutilsLogReader``.
"""

from __future__ import annotations

from pathlib import Path

import can


class CandumpWriter(can.Listener):
    """Line-buffered candump writer; every line is complete once written."""

    def __init__(self, path: str | Path, channel: str = "can0") -> None:
        self.path = Path(path)
        self.channel = channel
        self._file = open(self.path, "w", encoding="ascii", buffering=1 << 16)

    def on_message_received(self, msg: can.Message) -> None:
        ident = f"{msg.arbitration_id:08X}" if msg.is_extended_id else f"{msg.arbitration_id:03X}"
        us = round(msg.timestamp * 1e6)
        self._file.write(f"({us // 1_000_000}.{us % 1_000_000:06d}) {self.channel} {ident}#{msg.data.hex().upper()}\n")

    def stop(self) -> None:
        if not self._file.closed:
            self._file.close()

    def __enter__(self) -> CandumpWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
