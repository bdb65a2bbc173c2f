"""Trace writers and readers, chosen by file suffix.

``open_writer(path, header)`` gives a ``can.Listener`` that writes in blocks
(see :mod:`hil.traces.base`); ``open_reader(path)`` gives the frames of any
supported trace, checked (see :mod:`hil.traces.reader`).
"""

from __future__ import annotations

from pathlib import Path

from hil.errors import HilError
from hil.traces.asc import AscWriter
from hil.traces.base import BlockWriter, TraceError, TraceHeader
from hil.traces.blf import BlfWriter
from hil.traces.candump import CandumpWriter
from hil.traces.csv import CsvWriter
from hil.traces.mf4 import Mf4Writer
from hil.traces.reader import FORMATS, TraceReader, open_reader
from hil.traces.trc import TrcWriter

WRITERS: dict[str, type[BlockWriter]] = {w.suffix: w for w in (AscWriter, BlfWriter, CandumpWriter, TrcWriter,
                                                                Mf4Writer, CsvWriter)}

__all__ = ["FORMATS", "WRITERS", "TraceError", "TraceHeader", "TraceReader", "check_log_path", "open_reader",
           "open_writer"]


def check_log_path(path: str | Path) -> Path:
    """``path`` if a log can be written there (a known suffix, an existing directory)."""
    path = Path(path)
    if path.suffix.lower() not in WRITERS:
        got = f"suffix {path.suffix!r}" if path.suffix else "no suffix"
        raise HilError(f"--log {path}: unsupported log format ({got}; supported: {', '.join(WRITERS)})")
    if not path.parent.is_dir():
        raise HilError(f"--log {path}: directory {path.parent} does not exist")
    return path


def open_writer(path: str | Path, header: TraceHeader | None = None) -> BlockWriter:
    """A writer for ``path`` by its suffix (a context manager and a ``can.Listener``)."""
    path = check_log_path(path)
    try:
        return WRITERS[path.suffix.lower()](path, header)
    except OSError as exc:
        raise HilError(f"{path}: cannot open log for writing: {exc.strerror}") from None
