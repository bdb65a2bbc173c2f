"""tests/conftest.py's real-time lock (under pytest-xdist a test marked ``realtime`` runs while no other
such test does) and its number of workers for ``-n auto``."""

import os
import subprocess
import sys

import pytest

#: exit 0 if this process gets the lock at once, 1 if another holds it
TRY_LOCK = """import fcntl, sys
with open(sys.argv[1], "w") as f:
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        sys.exit(1)
"""


@pytest.mark.realtime
def test_a_realtime_test_holds_the_lock_every_worker_shares(request, tmp_path_factory):
    if not hasattr(request.config, "workerinput"):
        pytest.skip("one pytest process without xdist workers takes no lock")
    lock = tmp_path_factory.getbasetemp().parent / "realtime.lock"
    assert lock.exists()
    assert subprocess.run([sys.executable, "-c", TRY_LOCK, str(lock)]).returncode == 1


def test_auto_starts_one_worker_more_than_the_cpus(monkeypatch):
    """``-n auto`` (README): the CPUs + 1; where PYTEST_XDIST_AUTO_NUM_WORKERS is set, xdist reads it."""
    from tests.conftest import pytest_xdist_auto_num_workers
    monkeypatch.delenv("PYTEST_XDIST_AUTO_NUM_WORKERS", raising=False)
    assert pytest_xdist_auto_num_workers(None) == len(os.sched_getaffinity(0)) + 1
    monkeypatch.setenv("PYTEST_XDIST_AUTO_NUM_WORKERS", "5")
    assert pytest_xdist_auto_num_workers(None) is None
