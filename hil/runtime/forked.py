"""A ``hil`` subcommand run in a fork of this process, with the part of ``subprocess.Popen`` that
:mod:`hil.runtime.processes` uses (``stdout.readline()``, ``communicate``, ``poll``, ``kill``, ``returncode``).

The child starts with every module the bench already imported. A fresh Python pays for numpy,
cantools and python-can again (and asammdf with pandas, where python-can is not imported through
:mod:`hil.mf4_import`): 0.5-1 s CPU on the host, 20-25 s under QEMU's software emulation, where
five ECU processes on one vCPU took over 2 minutes just to start (docs/vcan-guest.md).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Sequence

#: how often ``communicate`` looks whether the child has ended (s)
POLL_S = 0.05


class ForkedCommand:
    """``entry(argv)`` in a forked child; its stdout and stderr are pipes, its stdin /dev/null."""

    def __init__(self, entry: Callable[[list[str]], int], argv: Sequence[str]) -> None:
        self.args = list(argv)
        self.returncode: int | None = None
        out_r, out_w = os.pipe()
        err_r, err_w = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()  # what is buffered now must not be written twice
        self.pid = os.fork()
        if self.pid == 0:
            os.close(out_r)
            os.close(err_r)
            _child(entry, self.args, out_w, err_w)
        os.close(out_w)
        os.close(err_w)
        self.stdout = os.fdopen(out_r, "r")
        os.set_blocking(err_r, False)
        self._err_fd, self._err = err_r, bytearray()

    def poll(self) -> int | None:
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        self._read_err()
        return self.returncode

    def communicate(self, timeout: float | None = None) -> tuple[str, str]:
        """Wait for the end (``subprocess.TimeoutExpired`` after ``timeout`` s); the rest of stdout, all stderr."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            if deadline is not None and time.monotonic() > deadline:
                raise subprocess.TimeoutExpired(self.args, timeout)
            time.sleep(POLL_S)
        out = self.stdout.read()
        self.stdout.close()
        self._read_err()
        os.close(self._err_fd)
        return out, self._err.decode(errors="replace")

    def kill(self) -> None:
        if self.poll() is None:
            os.kill(self.pid, signal.SIGKILL)
            os.waitpid(self.pid, 0)
            self.returncode = -signal.SIGKILL

    def _read_err(self) -> None:
        try:
            while chunk := os.read(self._err_fd, 65536):
                self._err += chunk
        except (BlockingIOError, OSError):
            pass


def _child(entry: Callable[[list[str]], int], argv: list[str], out_fd: int, err_fd: int) -> None:
    """The forked child: stdio on the pipes, ``entry(argv)``, then ``os._exit`` (no atexit of the parent's)."""
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a fresh Python, not the parent's
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        null = os.open(os.devnull, os.O_RDONLY)
        for fd, target in ((null, 0), (out_fd, 1), (err_fd, 2)):
            os.dup2(fd, target)
            os.close(fd)
        sys.stdin, sys.stdout, sys.stderr = (open(0, closefd=False), open(1, "w", closefd=False),
                                             open(2, "w", closefd=False))
        code = entry(argv) or 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:
        traceback.print_exc()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(code)
