"""Worker pools that never outlive the process that started them.

Each worker asks the kernel (Linux ``prctl(PR_SET_PDEATHSIG)``) for SIGTERM when
its parent dies, however it dies (SIGTERM, SIGKILL, a crash), and exits at once
if the parent is already gone. Elsewhere the workers only have Python's own
clean-up.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import multiprocessing.pool
import os
import signal
from concurrent.futures import ProcessPoolExecutor

from hil.mf4_import import import_can_without_asammdf

PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int) -> None:
    """A pool initializer: this worker gets SIGTERM when ``parent_pid`` dies (Linux)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):  # not Linux: no such call
        return
    if os.getppid() != parent_pid:  # the parent died before the call above
        os._exit(1)


def spawned_worker_start(parent_pid: int) -> None:
    """A spawn pool's initializer: :func:`die_with_parent`, and python-can imported as ``hil`` does
    (:mod:`hil.mf4_import`), before a task's module imports it with asammdf."""
    die_with_parent(parent_pid)
    import_can_without_asammdf()


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """A process pool of ``workers`` (at least 1) that dies with this process."""
    return ProcessPoolExecutor(max_workers=max(1, workers), initializer=die_with_parent,
                               initargs=(os.getpid(),))


def spawn_pool(workers: int) -> multiprocessing.pool.Pool:
    """A ``multiprocessing`` pool of ``workers`` (at least 1), started by spawn, that dies with this
    process; unlike the executor it can ``terminate()`` the tasks in flight."""
    return multiprocessing.get_context("spawn").Pool(max(1, workers), initializer=spawned_worker_start,
                                                     initargs=(os.getpid(),))
