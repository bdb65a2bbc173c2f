"""The socketcan tests on a real kernel vcan0, run inside the QEMU guest of ``tools/vcan-guest``.

The host kernel here has no CAN, so ``tests/socketcan`` skips itself on the
host; this test boots the guest (about 6 s) and runs that directory there
(about 20 s in all). Where QEMU or a CAN-capable kernel image is missing,
``tools/vcan-guest --check`` says what is missing and this test skips with
that reason. Deselect it with ``--deselect tests/test_vcan_guest.py`` or
``-k 'not vcan_guest'``.
"""

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TOOL = ROOT / "tools" / "vcan-guest"
#: slow and wall-clock bound (the guest's kernel timers under TCG): the README runs it alone, after the
#: xdist run of the rest (beside another worker its BCM period and sender counts missed)
pytestmark = [pytest.mark.slow, pytest.mark.guest, pytest.mark.realtime]
TIMEOUT_S = 900  # the guest runs the bench in emulation (TCG): several minutes under load
#: first on the guest's PYTHONPATH: asammdf fails to import there, so ``import can`` skips MF4 (20 s a
#: Python start under emulation; the socketcan tests write no MF4 log)
WITHOUT_ASAMMDF = ROOT / "tests" / "socketcan" / "without_asammdf"


def _check() -> tuple[bool, str]:
    done = subprocess.run([str(TOOL), "--check"], capture_output=True, text=True, timeout=60)
    return done.returncode == 0, (done.stderr or done.stdout).strip()


def test_vcan_guest_runs_the_socketcan_tests():
    ok, why = _check()
    if not ok:
        pytest.skip(why or "tools/vcan-guest --check failed")
    # pyproject's addopts already has -q; a second -q would hide the "N passed" line
    cmd = [str(TOOL), sys.executable, "-m", "pytest", "tests/socketcan", "--color=no",
           "-p", "no:cacheprovider", "-s"]
    path = os.pathsep.join(p for p in (str(WITHOUT_ASAMMDF), os.environ.get("PYTHONPATH")) if p)
    env = {**os.environ, "VCAN_GUEST_TIMEOUT": str(TIMEOUT_S - 20),  # the guest gives up first
           "PYTHONPATH": path}
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, errors="replace", start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGTERM)  # the tool's trap stops QEMU
        try:
            out, _ = proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, _ = proc.communicate()
        pytest.fail(f"tools/vcan-guest did not finish in {TIMEOUT_S} s:\n{out}")
    print(out)
    assert proc.returncode == 0, f"exit {proc.returncode}:\n{out}"
    assert "after 'ip link del vcan0' mid-run: exit 2" in out  # our bench ran on vcan0 until it vanished
    assert "vcan0" in out
    assert "ours (RealtimeRun)" in out and "kernel BCM" in out  # the side-by-side scheduler comparison ran
    assert "passed" in out
