"""Logs stay valid when a run ends badly: SIGTERM mid-run, an ECU that raises."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import can
import pytest

from hil.runtime.bench_control import BenchEcu
from hil.cycles import load_cycle, truncate
from hil.errors import StepError
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.lockstep import LockstepRun
from hil.traces import WRITERS
from hil.traces.candump import parse_line
from hil.traces.logset import open_logs
from hil.vehicles import load_vehicle
from tests.hil.traces.conftest import HEADER


def _candump(path):
    with open(path) as f:
        return [parse_line(line.strip()) for line in f]


def _same(a, b):
    return len(a) == len(b) and all(x.arbitration_id == y.arbitration_id and bytes(x.data) == bytes(y.data)
                                    and abs(x.timestamp - y.timestamp) < 1e-6 for x, y in zip(a, b))


@pytest.mark.slow  # a subprocess run of the full UDDS
@pytest.mark.realtime  # the signal comes after a wall-clock wait for the log to grow
def test_sigterm_mid_run_leaves_blf_and_asc_readable_to_the_last_frame(tmp_path):
    logs = {s: tmp_path / f"run{s}" for s in (".blf", ".asc", ".log")}
    cmd = [sys.executable, "-m", "hil", "run", "conv-100kw", "--cycle", "udds",
           *(a for p in logs.values() for a in ("--log", str(p)))]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while (not logs[".log"].exists() or logs[".log"].stat().st_size < 2_000_000) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.stderr.read()
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        err = proc.communicate(timeout=60)[1]
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM and "hil: stopped by SIGTERM" in err and "Traceback" not in err
    reference = _candump(logs[".log"])
    assert 40_000 < len(reference) < 1_000_000  # stopped mid-run
    for suffix in (".blf", ".asc"):
        back = list(can.LogReader(logs[suffix]))
        assert _same(reference, back), suffix
    assert logs[".asc"].read_text().rstrip().endswith("End TriggerBlock")


class _Failing:
    """An ECU that raises at t = 1 s."""

    node, period_s, tx, rx = "BENCH", 0.1, {}, {}

    def step(self, t_s, rx):
        if t_s >= 1.0:
            raise RuntimeError("sensor fault")
        return {}


def test_an_ecu_exception_leaves_every_log_readable(tmp_path):
    pytest.importorskip("asammdf")
    vehicle, network = load_vehicle("conv-100kw"), Network.from_file(DBC_DEFAULT)
    cycle = truncate(load_cycle("udds"), 5.0)
    paths = [tmp_path / f"fail{s}" for s in WRITERS]
    with pytest.raises(StepError, match="sensor fault"):
        with LockstepRun(network, [*vehicle.build_ecus(cycle), _Failing()]) as run, \
                open_logs(paths, HEADER) as logs:
            run.add_listener(logs)
            run.run(cycle.duration_s)
    reference = _candump(tmp_path / "fail.log")
    assert reference and reference[-1].timestamp == pytest.approx(0.998)  # DRIVER's, 8 ms into the last tick
    for path in paths:
        assert _same(reference, list(can.LogReader(path))), path.suffix
