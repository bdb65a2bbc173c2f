"""The logs of one run: every writer fed each frame, closed whatever happens, stopped cleanly by signals.

While a run with logs is going, SIGTERM and SIGINT only set a flag; the next
frame handed to the logs raises :class:`RunInterrupted` (a ``KeyboardInterrupt``)
between two frames, so no writer is cut inside a block, and the ``with``
closes every file. A second signal raises at once.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator, Sequence
from contextlib import ExitStack, contextmanager
from pathlib import Path

import can

from hil.traces import BlockWriter, TraceHeader, open_writer

SIGNALS = (signal.SIGTERM, signal.SIGINT)


class RunInterrupted(KeyboardInterrupt):
    """The run was stopped by a signal; the logs are closed and valid."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class LogSet:
    """A listener that gives every frame to each writer, then honours a pending stop."""

    def __init__(self, writers: Sequence[BlockWriter]) -> None:
        self.writers = list(writers)
        self._calls = [w.on_message_received for w in self.writers]
        self._frame_calls = [w.on_frame for w in self.writers]
        #: the frame-fields path (``BlockWriter.on_frame``) where every writer has one, else None
        self.on_frame = self._on_frame if self.writers and None not in self._frame_calls else None
        self.stop_signal: int | None = None

    def __call__(self, msg: can.Message) -> None:
        for call in self._calls:
            call(msg)
        self._stop_if_signalled()

    on_message_received = __call__

    def _on_frame(self, timestamp_s: float, frame_id: int, is_extended_id: bool, data: bytes) -> None:
        for call in self._frame_calls:
            call(timestamp_s, frame_id, is_extended_id, data)
        self._stop_if_signalled()

    def _stop_if_signalled(self) -> None:
        """Between two frames: a pending SIGTERM or SIGINT stops the run (the writers' blocks are whole)."""
        if self.stop_signal is not None:
            raise RunInterrupted(self.stop_signal)

    def _on_signal(self, signum, frame) -> None:
        if self.stop_signal is not None:
            raise RunInterrupted(signum)
        self.stop_signal = signum


@contextmanager
def _stop_on_signals(logs: LogSet) -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, logs._on_signal) for s in SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextmanager
def open_logs(paths: Sequence[str | Path], header: TraceHeader) -> Iterator[LogSet | None]:
    """The writers for ``paths`` (None without paths); all are closed when the block ends."""
    if not paths:
        yield None
        return
    with ExitStack() as stack:
        logs = LogSet([])
        stack.enter_context(_stop_on_signals(logs))  # entered first, left last: a signal while closing waits
        logs.__init__([stack.enter_context(open_writer(p, header)) for p in paths])
        yield logs
