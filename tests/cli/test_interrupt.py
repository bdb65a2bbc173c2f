"""Ctrl-C in a real-time run: exit 130 and one line, no traceback from the run or any child process."""

import os
import signal
import subprocess
import sys
import time

import pytest


@pytest.mark.slow
@pytest.mark.realtime
def test_ctrl_c_in_a_realtime_run_is_quiet():
    """SIGINT to the whole process group, as a terminal's Ctrl-C: the stall monitor's canaries printed two
    KeyboardInterrupt tracebacks."""
    proc = subprocess.Popen([sys.executable, "-m", "hil.cli", "run", "glider", "--cycle", "udds", "--duration", "20",
                             "--realtime", "--bus", "virtual"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        time.sleep(2.0)  # started: the canaries watch, the ECUs run
        assert proc.poll() is None, proc.communicate()
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines()[-1] == "hil: interrupted"


def test_ctrl_c_while_the_command_starts_is_one_line(monkeypatch, capsys):
    """Before the subcommand runs (its modules still importing) a Ctrl-C gave the parent's own traceback."""
    import hil.cli

    def interrupted():
        raise KeyboardInterrupt
    monkeypatch.setattr(hil.cli, "build_parser", interrupted)
    assert hil.cli.main(["run", "glider", "--cycle", "udds"]) == 130
    assert capsys.readouterr().err == "hil: interrupted\n"


def test_a_canary_whose_run_is_gone_exits_quietly():
    """Its run killed (or interrupted as the canaries started), a canary wrote into a closed pipe: a traceback."""
    proc = subprocess.Popen([sys.executable, "-m", "hil.runtime.stall_monitor", "-1", "1000000", "2000000"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()  # nobody reads what it says
    proc.stdin.close()  # its run is over
    assert proc.wait(timeout=30) == 1
    assert proc.stderr.read() == ""
