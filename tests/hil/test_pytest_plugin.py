"""hil.pytest_plugin: a scenario whose DUT verdict fails fails its test at teardown, and the session
exits 3 (hil.dut.DUT_FAILURE) instead of pytest's 1; a test marked ``hil_dut_fails`` expects it."""

import subprocess
import sys

from hil.dut import DUT_FAILURE

SCENARIOS = '''
import pytest


def _run(bench, can_bus, stray):
    bench.load("conv-100kw", pedals=[(0, 30, 0), (2, 30, 0)])
    for _ in range(stray):  # two HVSC_EngineCmd frames of one counter beside the HVSC's: the second is stale
        can_bus.send("HVSC_EngineCmd", at_s=1.0, counter=7, EngineTorqueReq=40)
    return bench.result


def test_stray_commands(bench, can_bus):
    assert _run(bench, can_bus, 2).dut["failed"]  # passes: the teardown fails it


@pytest.mark.hil_dut_fails
def test_stray_commands_expected(bench, can_bus):
    assert _run(bench, can_bus, 2).dut["failed"]


def test_clean(bench, can_bus):
    assert not _run(bench, can_bus, 0).dut["failed"]
'''


def _pytest(tmp_path, *select):
    (tmp_path / "test_scenarios.py").write_text(SCENARIOS)
    return subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-rA", "test_scenarios.py",
                           *select], cwd=tmp_path, capture_output=True, text=True, timeout=120)


def test_a_failed_dut_fails_its_test_and_the_session_exits_3(tmp_path):
    proc = _pytest(tmp_path)
    assert proc.returncode == DUT_FAILURE, proc.stdout
    assert "3 passed, 1 error" in proc.stdout, proc.stdout  # the test passed; its teardown failed
    assert "ERROR at teardown of test_stray_commands _" in proc.stdout, proc.stdout
    assert "\nthe device under test failed: HVSC: 1 frame(s) rejected (stale_counter 1)\n" in proc.stdout


def test_other_failures_keep_pytest_s_code(tmp_path):
    assert _pytest(tmp_path, "-k", "expected or clean").returncode == 0
    (tmp_path / "test_plain.py").write_text("def test_no():\n    assert False\n")
    proc = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "test_plain.py"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stdout
