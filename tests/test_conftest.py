"""tests/conftest.py under pytest-xdist: a test marked ``realtime`` runs while no other such test does
(a lock), and the real-time modules are one work unit (so no worker waits for the lock)."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _conftest():
    """tests/conftest.py as a module of its own (``--import-mode=importlib`` puts no test dir on the path)."""
    spec = importlib.util.spec_from_file_location("tests_conftest", ROOT / "tests" / "conftest.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module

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


def test_the_scan_finds_the_module_of_every_test_marked_realtime(request):
    """Of this session's tests (the whole suite's when it runs whole)."""
    marked = {item.nodeid.split("::")[0] for item in request.session.items if item.get_closest_marker("realtime")}
    found = _conftest().realtime_modules(ROOT)
    assert marked <= found, marked - found
    assert "tests/hil/runtime/test_realtime.py" in found and "tests/test_conftest.py" in found
    assert "tests/hil/traces/test_formats.py" not in found  # no real-time test there


def test_the_real_time_modules_are_one_work_unit_and_the_others_their_own():
    conftest = _conftest()
    work_unit, REALTIME_UNIT = conftest.work_unit, conftest.REALTIME_UNIT
    together = {"tests/a/test_rt.py", "tests/test_rt2.py"}
    assert work_unit("tests/a/test_rt.py::test_one[x]", together) == REALTIME_UNIT
    assert work_unit("tests/test_rt2.py::K::test_two", together) == REALTIME_UNIT
    assert work_unit("tests/a/test_other.py::test_three", together) == "tests/a/test_other.py"
