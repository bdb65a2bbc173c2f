"""Shared helpers: run the CLI in-process and capture what it prints."""

import fcntl
import json
import os
from pathlib import Path

import pytest

from hil.cli import main


class CliResult:
    def __init__(self, code, out, err):
        self.code, self.out, self.err = code, out, err

    def json(self):
        return json.loads(self.out)


@pytest.fixture
def saved_figures(monkeypatch) -> list:
    """Every matplotlib figure saved during the test, kept for its artists (the PNG is still written)."""
    import matplotlib.figure
    saved: list = []
    original = matplotlib.figure.Figure.savefig
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig",
                        lambda self, *a, **k: saved.append(self) or original(self, *a, **k))
    return saved


@pytest.fixture
def hil(capsys):
    """``hil(*args)`` runs the command line in this process."""
    def run(*args):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse usage errors
            code = exc.code
        captured = capsys.readouterr()
        return CliResult(code, captured.out, captured.err)
    return run


LAUNCH_CYCLE_S = 16


@pytest.fixture(scope="session")
def launch_cycle(tmp_path_factory):
    """A 16 s cycle CSV for real-time runs: still 1 s, up to 8 m/s in 6 s, cruise 4 s, brake to rest in
    4 s, still 1 s (a launch, a cruise and a stop in 1600 ticks)."""
    points = [(0, 0.0), (1, 0.0), (7, 8.0), (11, 8.0), (15, 0.0), (LAUNCH_CYCLE_S, 0.0)]
    rows = ["time_s,speed_mps,grade"]
    for (t0, v0), (t1, v1) in zip(points, points[1:]):
        rows += [f"{t},{v0 + (v1 - v0) * (t - t0) / (t1 - t0):.3f},0" for t in range(t0, t1)]
    rows.append(f"{LAUNCH_CYCLE_S},0.0,0")
    path = tmp_path_factory.mktemp("cycle") / "launch.csv"
    path.write_text("\n".join(rows) + "\n")
    return path


#: each module's measured seconds (tools/suite-durations): only the order of the modules below
DURATIONS = Path(__file__).with_name("durations.json")


def _recorded_seconds() -> dict[str, float]:
    try:
        return json.loads(DURATIONS.read_text())
    except (OSError, ValueError):
        return {}


def pytest_collection_modifyitems(config, items):
    """Longest first, for ``-n auto`` (README): the QEMU guest's module, then the modules by their
    recorded time (``durations.json``, longest first), then the other modules with a slow test, then
    the rest, each module's tests kept together and in their order (so a module fixture is set up once
    per worker). Without xdist the order changes nothing but the run's order."""
    seconds = _recorded_seconds()

    def rank(item):
        return 0 if item.get_closest_marker("guest") else 2 if item.get_closest_marker("slow") else 3
    module_key: dict[str, tuple] = {}
    for item in items:
        module = item.nodeid.split("::")[0]
        r = min(rank(item), module_key.get(module, (3,))[0])
        module_key[module] = (r,) if r == 0 or module not in seconds else (1, -seconds[module])
    items.sort(key=lambda item: module_key[item.nodeid.split("::")[0]])  # stable: collection order within


def pytest_xdist_auto_num_workers(config):
    """``-n auto``: one worker more than the CPUs we may run on. A worker in a real-time test (one at a
    time, below) leaves most of its CPU idle, waiting on the wall clock and its ECU processes; the extra
    worker fills it. PYTEST_XDIST_AUTO_NUM_WORKERS still decides where it is set."""
    if os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS"):
        return None
    return len(os.sched_getaffinity(0)) + 1


@pytest.fixture(autouse=True)
def one_realtime_test_at_a_time(request, tmp_path_factory):
    """Under pytest-xdist, a test marked ``realtime`` holds a lock that the run's workers share (their
    base temps have one parent). Two real-time benches at once put twice the SCHED_FIFO ECUs on the
    2 CPUs, and each delays the other's activations: deadline misses no stall explains (of three pairs
    of 16 s conv-100kw runs, one run missed by 5.5 ms; with two busy SCHED_OTHER processes beside it
    instead, three runs missed nothing). One process runs one test at a time and takes no lock, so a
    pytest that a test starts cannot wait for its parent's lock."""
    if request.node.get_closest_marker("realtime") is None or not hasattr(request.config, "workerinput"):
        yield
        return
    with open(tmp_path_factory.getbasetemp().parent / "realtime.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield
