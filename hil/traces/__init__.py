"""Trace writers and readers, chosen by file suffix."""

from __future__ import annotations

from pathlib import Path

from hil.errors import HilError
from hil.traces.candump import CandumpWriter

WRITERS = {".log": CandumpWriter}


def open_writer(path: str | Path):
    """A writer for ``path`` by its suffix (a context manager and a ``can.Listener``)."""
    path = Path(path)
    writer = WRITERS.get(path.suffix.lower())
    if writer is None:
        raise HilError(f"{path}: unsupported log format {path.suffix!r} (supported: {', '.join(WRITERS)})")
    try:
        return writer(path)
    except OSError as exc:
        raise HilError(f"{path}: cannot open log for writing: {exc.strerror}") from None
