"""``hil run --fault`` / ``--scenario``: the faults block of the results, the vehicle-file switch, bad specs."""

from __future__ import annotations

import contextlib
import io
import json

import pytest

from hil.cli import main


def expect_error(result, *fragments):
    """One clear line, exit code 2, no traceback (as tests/cli/test_bad_input.py checks)."""
    assert result.code == 2, result.err
    assert result.err.startswith("hil: error: ") and "Traceback" not in result.err
    assert len(result.err.strip().splitlines()) == 1
    for f in fragments:
        assert f in result.err, result.err

ECM_DROP = "drop:ECM_Status@300s+1s"


@pytest.fixture(scope="module")
def runs():
    """The must-show run (to just after the fault), with and without the HVSC's monitoring."""
    out = {}
    for label, extra in (("monitored", []), ("blind", ["--set", "monitor.enabled=false"])):
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(["run", "conv-100kw", "--cycle", "udds", "--duration", "310", "--fault", ECM_DROP,
                         "--json", *extra]) == 0
        out[label] = json.loads(buf.getvalue())
    return out


@pytest.mark.slow
def test_the_json_reports_detection_and_recovery(runs):
    [entry] = runs["monitored"]["faults"]
    assert entry["fault"] == ECM_DROP and entry["start_s"] == 300.0 and entry["end_s"] == 301.0
    assert entry["frames_affected"] == 100
    assert entry["detected_ms"] == 30.0 and entry["state"] == "SafeState" and entry["diag_code"] == 0x1003
    assert entry["reported_ms"] is not None and 30.0 <= entry["reported_ms"] <= 130.0  # 100 ms HVSC_Status
    assert entry["recovered_s"] == pytest.approx(301.21) and entry["recovery_ms"] == pytest.approx(210.0)


@pytest.mark.slow
def test_without_the_monitoring_nothing_is_detected(runs):
    [entry] = runs["blind"]["faults"]
    assert entry["detected_ms"] is None and entry["state"] == "Ready" and entry["recovered_s"] is None
    assert entry["frames_affected"] == 100


def test_a_scenario_file_with_every_fault_kind_keeps_the_bench_and_its_log(hil, tmp_path):
    scenario = tmp_path / "all.yaml"
    scenario.write_text("""description: one of each, one after the other
faults:
  - drop:ECM_Status@25s+0.5s
  - drop:ECM_Status@27s
  - {kind: delay, target: ECM_Status, at: 29s, for: 0.5s, by: 50ms}
  - duplicate:ECM_Limits@31s+0.5s
  - corrupt:DRIVER_Pedals@33s+0.5s
  - freeze:ECM_Limits@35s+0.5s
  - stuck:ECM_Status.EngineTorque@37s+0.5s,value=150
  - range:DRIVER_Pedals.AccelPedalPos@39s+0.5s
  - babble:VDS@41s+0.5s
  - busoff:ECM@43s+0.5s
""")
    log = tmp_path / "run.asc"
    result = hil("run", "conv-100kw", "--cycle", "udds", "--duration", 50, "--scenario", scenario,
                 "--log", log, "--json")
    assert result.code == 0, result.err
    faults = result.json()["faults"]
    assert [f["kind"] for f in faults] == ["drop", "drop", "delay", "duplicate", "corrupt", "freeze", "stuck",
                                           "range", "babble", "busoff"]
    assert all(f["detected_ms"] is not None and f["detected_ms"] <= 30.0 for f in faults), faults
    assert [f["state"] for f in faults].count("SafeState") == 9
    assert all(f["recovered_s"] is not None for f in faults)
    decoded = hil("decode", log)
    assert decoded.code == 0, decoded.err


@pytest.mark.parametrize("spec,fragments", [
    ("drop:NOSUCH@300s", ["unknown message 'NOSUCH'", "ECM_Status"]),
    ("drop:ECM_Status@-3s", ["negative start '-3s'"]),
    ("drop:ECM_Status@3s+-1s", ["negative duration"]),
    ("explode:ECM_Status@3s", ["unknown fault kind 'explode'"]),
    ("drop:ECM_Status", ["expected KIND:TARGET@START"]),
    ("drop:ECM_Status@soon", ["start 'soon' is not a time"]),
    ("delay:ECM_Status@3s+1s", ["a delay needs by=TIME"]),
    ("drop:ECM_Status@3s,by=5ms", ["unknown option 'by=5ms' for drop"]),
    ("stuck:ECM_Status.Nope@3s", ["ECM_Status has no data signal 'Nope'"]),
    ("stuck:ECM_Status@3s", ["has no data signal ''"]),
    ("range:ECM_Limits.EngineTorqueMax@3s", ["covers its whole 16-bit field"]),
    ("range:DRIVER_Pedals.AccelPedalPos@3s,value=50", ["must be outside"]),
    ("busoff:NOBODY@3s", ["unknown node 'NOBODY'", "ECM"]),
    ("babble:VDS@3s+1s,rate=1e9", ["rate=1e+09: expected flood frames per second above 0 and at most 21277"]),
], ids=lambda v: v if isinstance(v, str) else None)
def test_bad_fault_specs(hil, spec, fragments):
    expect_error(hil("run", "conv-100kw", "--cycle", "udds", "--fault", spec), f"fault {spec!r}", *fragments)


def test_bad_scenario_files(hil, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("faults:\n  - drop:ECM_Status@1s\n  - drop:Nope@2s\n")
    expect_error(hil("run", "conv-100kw", "--cycle", "udds", "--scenario", path), str(path), "faults[1]",
                 "unknown message 'Nope'")
    path.write_text("fault: []\n")
    expect_error(hil("run", "conv-100kw", "--cycle", "udds", "--scenario", path), "expected a mapping with a list")
    expect_error(hil("run", "conv-100kw", "--cycle", "udds", "--scenario", tmp_path / "none.yaml"),
                 "cannot read scenario file")


def test_faults_need_this_process_bus(hil):
    expect_error(hil("run", "conv-100kw", "--cycle", "udds", "--no-bus", "--fault", "drop:ECM_Status@1s"),
                 "not with --no-bus")
