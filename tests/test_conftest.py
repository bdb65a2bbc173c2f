"""tests/conftest.py's real-time lock: under pytest-xdist a test marked ``realtime`` runs while no other
such test does."""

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
