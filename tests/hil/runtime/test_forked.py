"""A hil subcommand in a forked child: the Popen part hil.runtime.processes uses."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from hil.runtime.forked import ForkedCommand


def _talk(argv: list[str]) -> int:
    print("READY", flush=True)
    print(f"args {' '.join(argv)}")
    print("to stderr", file=sys.stderr)
    return int(argv[0])


def _sleep(argv: list[str]) -> int:
    time.sleep(float(argv[0]))
    return 0


def _fail(argv: list[str]) -> int:
    raise RuntimeError("broken entry")


def test_stdout_lines_stderr_and_exit_status_come_back():
    proc = ForkedCommand(_talk, ["3", "x"])
    assert proc.stdout.readline().strip() == "READY"
    out, err = proc.communicate(timeout=10)
    assert out == "args 3 x\n" and err == "to stderr\n"
    assert proc.returncode == 3 and proc.poll() == 3


def test_a_child_that_does_not_end_times_out_and_is_killed():
    proc = ForkedCommand(_sleep, ["30"])
    assert proc.poll() is None
    with pytest.raises(subprocess.TimeoutExpired):
        proc.communicate(timeout=0.2)
    proc.kill()
    assert proc.poll() == -9


def test_an_exception_in_the_entry_is_exit_1_with_its_traceback():
    proc = ForkedCommand(_fail, [])
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 1 and out == ""
    assert "RuntimeError: broken entry" in err.splitlines()[-1]
