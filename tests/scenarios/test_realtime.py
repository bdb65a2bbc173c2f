"""The same scenario test in real time: ``--hil-realtime --hil-bus udp_multicast`` in a private netns."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

NETNS = "ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec \"$@\""
HERE = Path(__file__).resolve().parent


def netns_available() -> bool:
    return shutil.which("unshare") is not None and subprocess.run(
        ["unshare", "-n", "sh", "-c", NETNS, "sh", "true"], capture_output=True).returncode == 0


@pytest.mark.slow
@pytest.mark.realtime
@pytest.mark.skipif(not netns_available(), reason="needs `unshare -n` (a private network namespace)")
def test_a_bus_off_scenario_passes_in_real_time_over_udp_multicast():
    test = f"{HERE / 'test_faults_conventional.py'}::test_fault_is_detected_and_reaches_the_safe_state[busoff]"
    cmd = [sys.executable, "-m", "pytest", test, "-p", "no:cacheprovider", "--hil-realtime", "--hil-bus",
           "udp_multicast", "-rA"]
    proc = subprocess.run(["unshare", "-n", "sh", "-c", NETNS, "sh", *cmd], capture_output=True, text=True,
                          timeout=120, cwd=HERE.parents[1])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "1 passed" in proc.stdout
