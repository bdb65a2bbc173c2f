"""Read any supported trace, checked: one clear :class:`TraceError` for a file that cannot be trusted.

The format is chosen by suffix and confirmed by the content (a BLF file named
``.asc`` is reported as such); ``NAME.SUFFIX.gz`` is read through gzip, as python-can
does. A text file may lack its final newline if its last line is a whole frame (a line
cut short is ``truncated``); an ASC file without ``End TriggerBlock`` is read with a
warning (``notes``); a BLF file must be as long as its header says. Time may step back by at most ``REORDER_WINDOW_S`` (several senders on one bus stamp
their frames a few µs out of order: such frames are put back in time order and
counted); a larger step back is corruption. Parsing is python-can's (ASC, BLF, TRC,
CSV, MF4) or ours (candump, also from standard input as ``-``).
"""

from __future__ import annotations

import gc
import gzip
import heapq
import io
import logging
import sys
from collections.abc import Iterator
from pathlib import Path

import can

from hil.mf4_import import load_mf4
from hil.traces.base import TraceError, TraceHeader
from hil.traces.blf import read_app_text
from hil.traces.candump import parse_line, read_candump

FORMATS = {".asc": "ASC (Vector ASCII)", ".blf": "BLF (Vector binary)", ".log": "candump",
           ".trc": "TRC (PEAK)", ".mf4": "MF4 (ASAM MDF 4)", ".csv": "CSV (python-can)"}
TEXT = {".asc", ".log", ".trc", ".csv"}
#: time may step back by this much (float rounding of the formats) without being counted
BACKWARDS_TOLERANCE_S = 1e-6
#: frames up to this much earlier than the latest one are reordered; more is corruption
REORDER_WINDOW_S = 0.1


def sniff(head: bytes) -> str | None:
    """The suffix of the format ``head`` (the file's first bytes) looks like, if any."""
    if head.startswith(b"LOGG"):
        return ".blf"
    if head.startswith((b"MDF     ", b"UnFinMF ")):
        return ".mf4"
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError as exc:
        if exc.start < len(head) - 4:  # not just a character cut at the end of the sample
            return None
        text = head[:exc.start].decode("utf-8")
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    if not lines:
        return None
    first = lines[0]
    if first.startswith(("date ", "base ", "//")):
        return ".asc"
    if first.startswith(";"):
        return ".trc"
    if first.startswith("timestamp,arbitration_id"):
        return ".csv"
    if parse_line(first) is not None:
        return ".log"
    return None


def _header_lines(path: Path, suffix: str, reader, compressed: bool = False) -> list[str]:
    if suffix in (".asc", ".trc"):
        opener = gzip.open if compressed else open
        with opener(path, "rt", encoding="utf-8", errors="replace") as f:
            head = [next(f, "") for _ in range(40)]
        return [ln.lstrip("/; ") for ln in head if ln.startswith(("//", ";"))]
    if suffix == ".blf":
        return (read_app_text(path) or "").splitlines()
    if suffix == ".mf4":
        return str(getattr(reader._mdf.header, "comment", "") or "").splitlines()
    return []


class TraceReader:
    """The frames of one trace, in order; ``header`` is the run header where the format keeps one."""

    def __init__(self, path: str | Path) -> None:
        self.name = str(path)
        self.header: TraceHeader | None = None
        self.notes: list[str] = []  # warnings for the user (an ASC without End TriggerBlock ...)
        if self.name == "-":
            self.path, self.suffix = None, ".log"
            return
        self.path = Path(path)
        self.suffix = self.path.suffix.lower()
        self.compressed = self.suffix == ".gz"
        if self.compressed:
            self.suffix = Path(self.path.stem).suffix.lower()
        if self.suffix not in FORMATS or (self.compressed and self.suffix in (".blf", ".mf4")):
            got = f"suffix {self.path.suffix!r}" if self.path.suffix else "no suffix"
            raise TraceError(f"{self.name}: unsupported trace format ({got}; supported: {', '.join(FORMATS)})")
        if not self.path.is_file():
            raise TraceError(f"{self.name}: trace file not found")
        try:
            with self._open_bytes() as f:
                head = f.read(4096)
                if self.compressed:
                    tail = head[-1:]
                    while chunk := f.read(1 << 20):
                        tail = chunk[-1:]
                    self.size, self._last_byte = f.tell(), tail
                else:
                    f.seek(0, io.SEEK_END)
                    self.size = f.tell()
                    if self.size:
                        f.seek(-1, io.SEEK_END)
                    self._last_byte = f.read(1)
        except (OSError, EOFError) as exc:  # a .gz that is not one, or cut short
            raise TraceError(f"{self.name}: not a gzip-compressed {FORMATS[self.suffix]} trace: {_detail(exc)}") from None
        if not head:
            raise TraceError(f"{self.name}: empty file, not a {FORMATS[self.suffix]} trace")
        looks = sniff(head)
        if looks is None:
            raise TraceError(f"{self.name}: not a {FORMATS[self.suffix]} trace (unrecognised content "
                             f"starting {head[:16]!r})")
        if looks != self.suffix:
            raise TraceError(f"{self.name}: the content is {FORMATS[looks]}, not {FORMATS[self.suffix]}: "
                             f"rename it to {self.path.stem}{looks}")
        #: a text file whose last line has no newline: it must still be a whole frame
        self.unterminated = self.suffix in TEXT and self._last_byte not in (b"\n", b"\r")

    def _open_bytes(self):
        assert self.path is not None
        return gzip.open(self.path, "rb") if self.compressed else open(self.path, "rb")

    def _truncated(self) -> TraceError:
        return TraceError(f"{self.name}: truncated (the file ends inside a line)")

    def _frames(self) -> Iterator[can.Message]:
        if self.path is None:
            yield from (m for _, m in read_candump("<stdin>", sys.stdin))
            return
        if self.suffix == ".log":
            with io.TextIOWrapper(self._open_bytes(), encoding="ascii", errors="replace") as f:
                try:
                    yield from (m for _, m in read_candump(self.name, f))
                except TraceError:
                    if self.unterminated:  # the bad line is the cut last one
                        raise self._truncated() from None
                    raise
            return
        if self.suffix == ".asc":
            self._check_asc_end()
        if self.suffix == ".blf":
            self._check_blf_size()
        if self.suffix == ".mf4":
            load_mf4()
        reader, detail = _open_quietly(self.path)
        if reader is None:
            raise TraceError(f"{self.name}: not a readable {FORMATS[self.suffix]} trace: {detail}")
        skipped = _SkippedLines()
        last = None
        try:
            self.header = TraceHeader.parse(_header_lines(self.path, self.suffix, reader, self.compressed))
            with skipped:
                for last in reader:
                    yield last
        except TraceError:
            raise
        except Exception as exc:
            if self.unterminated:
                raise self._truncated() from None
            raise TraceError(f"{self.name}: not a readable {FORMATS[self.suffix]} trace: {_detail(exc)}") from None
        finally:
            reader.stop()
        if self.unterminated and (skipped.lines or (last is not None and _cut(last))):
            raise self._truncated()
        if skipped.lines:
            self.notes.append(f"{self.name}: {len(skipped.lines)} line(s) python-can could not parse, skipped "
                              f"(first: {skipped.lines[0]!r})")

    def _check_asc_end(self) -> None:
        with self._open_bytes() as f:
            if self.compressed:
                tail_bytes = b""
                while chunk := f.read(1 << 20):
                    tail_bytes = (tail_bytes + chunk)[-256:]
            else:
                f.seek(max(0, self.size - 256))
                tail_bytes = f.read()
        tail = tail_bytes.decode("utf-8", "replace").strip().splitlines()
        if not tail or tail[-1].strip().lower() != "end triggerblock":
            self.notes.append(f"{self.name}: no 'End TriggerBlock' at the end: the trace may be cut short")

    def _check_blf_size(self) -> None:
        from can.io.blf import FILE_HEADER_STRUCT
        with open(self.path, "rb") as f:
            data = f.read(FILE_HEADER_STRUCT.size)
        if len(data) < FILE_HEADER_STRUCT.size:
            raise TraceError(f"{self.name}: truncated (the BLF header is incomplete)")
        file_size = FILE_HEADER_STRUCT.unpack(data)[10]
        if file_size > 144 and self.size < file_size:
            raise TraceError(f"{self.name}: truncated ({self.size} bytes, the BLF header says {file_size})")

    def __iter__(self) -> Iterator[can.Message]:
        """The frames in time order; a frame stamped up to ``REORDER_WINDOW_S`` before the latest
        is moved into place and counted in ``backsteps`` (``max_backstep_s``)."""
        self.backsteps, self.max_backstep_s = 0, 0.0
        pending: list[tuple[float, int, can.Message]] = []
        latest, n = None, 0
        for n, msg in enumerate(self._frames(), 1):
            t = msg.timestamp
            if latest is not None and t < latest - BACKWARDS_TOLERANCE_S:
                if t < latest - REORDER_WINDOW_S:
                    raise TraceError(f"{self.name}: frame {n}: time goes backwards ({t:.6f} s after "
                                     f"{latest:.6f} s, more than the {REORDER_WINDOW_S * 1e3:g} ms "
                                     "a frame may be out of order)")
                self.backsteps += 1
                self.max_backstep_s = max(self.max_backstep_s, latest - t)
            latest = t if latest is None else max(latest, t)
            heapq.heappush(pending, (t, n, msg))
            while pending[0][0] < latest - REORDER_WINDOW_S:
                yield heapq.heappop(pending)[2]
        while pending:
            yield heapq.heappop(pending)[2]
        if n == 0 and self.path is not None:
            raise TraceError(f"{self.name}: no CAN frames in this {FORMATS[self.suffix]} trace")

    def backstep_warning(self) -> str | None:
        """A line for the user if frames were put back in time order, else None."""
        if not getattr(self, "backsteps", 0):
            return None
        return (f"{self.name}: {self.backsteps} frames stamped before the one read before them "
                f"(at most {self.max_backstep_s * 1e6:.0f} µs), put back in time order")

    def warnings(self) -> list[str]:
        """Every line for the user: the ``notes`` and the backstep warning."""
        backsteps = self.backstep_warning()
        return self.notes + ([backsteps] if backsteps else [])


class _SkippedLines(logging.Handler):
    """The lines python-can's text readers log as unparsable (and skip), while active."""

    LOGGERS = ("can.io.trc", "can.io.asc", "can.io.csv")

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        text = record.getMessage()
        self.lines.append(text.partition("message ")[2].strip("'") or text)

    def __enter__(self) -> _SkippedLines:
        """Take those loggers' warnings (whatever level the CLI set for ``can``), and only here."""
        self._saved = []
        for name in self.LOGGERS:
            logger = logging.getLogger(name)
            self._saved.append((logger, logger.level, logger.propagate))
            logger.addHandler(self)
            logger.setLevel(logging.WARNING)
            logger.propagate = False
        return self

    def __exit__(self, *exc) -> None:
        for logger, level, propagate in self._saved:
            logger.removeHandler(self)
            logger.setLevel(level)
            logger.propagate = propagate


def _cut(msg: can.Message) -> bool:
    """A data frame with fewer bytes than its DLC says: its line was cut short."""
    return not (msg.is_remote_frame or msg.is_error_frame) and len(msg.data) < (msg.dlc if not msg.is_fd else 0)


def _open_quietly(path: Path):
    """``(python-can reader, None)`` or ``(None, why)``; asammdf's half-built MDF4 complains in ``__del__``."""
    hook, sys.unraisablehook = sys.unraisablehook, lambda unraisable: None
    try:
        try:
            return can.LogReader(path), None
        except Exception as exc:  # the readers raise many kinds for a bad file
            detail = _detail(exc)
        gc.collect()
        return None, detail
    finally:
        sys.unraisablehook = hook


def _detail(exc: Exception) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def open_reader(path: str | Path) -> TraceReader:
    return TraceReader(path)
