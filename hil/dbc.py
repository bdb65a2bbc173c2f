"""Load a DBC file with cantools and turn every failure into a :class:`DbcError`."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import cantools

from hil.errors import DbcError


def load_dbc(path: str | Path):
    """Parse ``path`` (strictly: overlapping signals are errors) into a cantools database."""
    path = Path(path)
    if not path.is_file():
        raise DbcError(f"{path}: DBC file not found")
    try:
        db = cantools.database.load_file(str(path), database_format="dbc", strict=True)
    except Exception as exc:  # cantools raises many types; all mean "not a usable DBC"
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DbcError(f"{path}: not a valid DBC file: {detail}") from None
    if not db.messages:
        raise DbcError(f"{path}: the DBC defines no messages")
    for kind, values in (("frame id", [m.frame_id for m in db.messages]),
                         ("message name", [m.name for m in db.messages])):
        dupes = [v for v, n in Counter(values).items() if n > 1]
        if dupes:
            shown = ", ".join(hex(d) if isinstance(d, int) else d for d in dupes)
            raise DbcError(f"{path}: duplicate {kind}: {shown}")
    return db
