"""What every trace writer shares: the header it records and writing in blocks that stay valid.

A writer takes frames as a ``can.Listener``, in monotone time, and makes them durable in blocks:
every ``BLOCK_FRAMES`` frames, or ``BLOCK_S`` of wall time, whichever comes
first, the block goes to the operating system (a BLF container and its
header, a batch of MF4 records, the lines of a text file). ``stop()`` writes
the rest and closes; runs call it in a ``finally``, so an exception, a
vanished bus or SIGTERM leaves a file every reader opens.
"""

from __future__ import annotations

import platform
import time
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import can

from hil.errors import HilError

#: a block is at most this many frames ...
BLOCK_FRAMES = 2048
#: ... or this much wall time (checked every ``_CHECK_EVERY`` frames)
BLOCK_S = 0.1
_CHECK_EVERY = 64


class TraceError(HilError):
    """A trace that cannot be read (truncated, garbage, wrong format, time going backwards)."""


def _version(dist: str) -> str:
    try:
        return version(dist)
    except PackageNotFoundError:
        return "?"


@dataclass(frozen=True)
class TraceHeader:
    """What a trace records about the run that made it, where its format has room."""

    vehicle: str | None = None
    cycle: str | None = None
    dbc: str | None = None
    time_base: str = "virtual"  # "virtual" (lockstep, s since start) or "wall" (real time, Unix s)
    versions: dict[str, str] = field(default_factory=lambda: {
        "powertrain-hil": _version("powertrain-hil"), "python-can": _version("python-can"),
        "cantools": _version("cantools"), "python": platform.python_version()})

    def lines(self) -> list[str]:
        """``key: value`` lines, the same in every format's comment syntax."""
        out = [f"{k}: {v}" for k, v in (("vehicle", self.vehicle), ("cycle", self.cycle), ("dbc", self.dbc))
               if v is not None]
        out.append(f"time: {self.time_base}")
        out.append("versions: " + ", ".join(f"{k} {v}" for k, v in self.versions.items()))
        return out

    @classmethod
    def parse(cls, lines) -> TraceHeader | None:
        """The header back from its ``key: value`` lines (None if there is none)."""
        found = {}
        for line in lines:
            key, sep, value = line.strip().partition(": ")
            if sep and key in ("vehicle", "cycle", "dbc", "time"):
                found["time_base" if key == "time" else key] = value.strip()
        return cls(**found) if found else None


def _restamped(msg: can.Message, timestamp_s: float) -> can.Message:
    return can.Message(timestamp=timestamp_s, arbitration_id=msg.arbitration_id, data=msg.data,
                       is_extended_id=msg.is_extended_id, is_remote_frame=msg.is_remote_frame,
                       is_error_frame=msg.is_error_frame, is_fd=msg.is_fd, bitrate_switch=msg.bitrate_switch,
                       error_state_indicator=msg.error_state_indicator, dlc=msg.dlc, channel=msg.channel,
                       is_rx=msg.is_rx, check=False)


class BlockWriter(can.Listener):
    """Counts frames and calls ``flush_block()`` once a block is full; subclasses write.

    Timestamps are written monotone: a frame stamped before the previous one (several
    senders on one bus, a few µs apart) is written at the previous one's time and counted
    in ``restamped``."""

    suffix = ""

    def __init__(self, path: str | Path, header: TraceHeader | None = None) -> None:
        self.path = Path(path)
        self.header = header or TraceHeader()
        self.frames = 0
        #: frames stamped before the previous one, written at the previous one's time
        self.restamped = 0
        self._latest_s = float("-inf")
        self._since_flush = 0
        self._flushed_at = time.monotonic()

    def write(self, msg: can.Message) -> None:
        raise NotImplementedError

    def flush_block(self) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    #: ``on_frame(timestamp_s, frame_id, is_extended_id, data)``, where a writer has it (no
    #: ``can.Message`` needed; the lockstep channel calls it); None: frames come as messages
    on_frame = None

    def on_message_received(self, msg: can.Message) -> None:
        stamp = self._monotone(msg.timestamp)
        if stamp != msg.timestamp:  # several senders: stamped a few µs out of order
            msg = _restamped(msg, stamp)
        self.write(msg)
        self._written()

    __call__ = on_message_received

    def _monotone(self, timestamp_s: float) -> float:
        """The time to write a frame stamped ``timestamp_s`` at (never before the previous frame's)."""
        if timestamp_s < self._latest_s:
            self.restamped += 1
            return self._latest_s
        self._latest_s = timestamp_s
        return timestamp_s

    def _written(self) -> None:
        """Count a frame written; flush the block once it is full (or old)."""
        self.frames += 1
        n = self._since_flush = self._since_flush + 1
        if n % _CHECK_EVERY == 0 and (n >= BLOCK_FRAMES or time.monotonic() - self._flushed_at >= BLOCK_S):
            self.flush()

    def flush(self) -> None:
        self.flush_block()
        self._since_flush = 0
        self._flushed_at = time.monotonic()

    def stop(self) -> None:
        """Write what is left and close (idempotent)."""
        if getattr(self, "_stopped", False):
            return
        self._stopped = True
        self.close()

    def __enter__(self) -> BlockWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
