"""The same scenario test in real time: ``--hil-realtime --hil-bus udp_multicast`` in a private netns."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.realtime_runs import in_netns, netns_available

HERE = Path(__file__).resolve().parent
#: pytest's last line: bare under -q (pyproject's addopts), between ='s without it
SUMMARY = re.compile(r"^=* ?1 passed, 1 error in ", re.M)
#: the plugin's verdict, a teardown error of the scenario, when a miss has no stall to explain it
VERDICT = re.compile(r"ERROR at teardown of .*\n\d+ deadline miss\(es\), \d+ unexplained \(stall monitor: ")


@pytest.mark.slow
@pytest.mark.realtime
@pytest.mark.skipif(not netns_available(), reason="needs `unshare -n` (a private network namespace)")
def test_a_bus_off_scenario_passes_in_real_time_over_udp_multicast():
    test = f"{HERE / 'test_faults_conventional.py'}::test_fault_is_detected_and_reaches_the_safe_state[busoff]"
    cmd = [sys.executable, "-m", "pytest", test, "-p", "no:cacheprovider", "--hil-realtime", "--hil-bus",
           "udp_multicast", "-rA"]
    proc = subprocess.run(in_netns(*cmd), capture_output=True, text=True,
                          timeout=120, cwd=HERE.parents[1])
    out = proc.stdout + proc.stderr
    assert "1 passed" in proc.stdout, out
    # timing is for benchmarks/ (tests/realtime_runs.py): the plugin's miss verdict alone may fail it here
    assert proc.returncode == 0 or (SUMMARY.search(proc.stdout) and VERDICT.search(proc.stdout)), out
