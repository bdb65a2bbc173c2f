"""An outside HVSC that misbehaves (tests/examples/misbehaving_hvsc.py) drives conv-100kw in real time,
every ECU its own process, over udp_multicast in a private network namespace: the plant reacts, the
verdict says why, and the run exits with the DUT-failure code."""

import json
import shlex
import sys
from pathlib import Path

import pytest

from hil.dut import DUT_FAILURE
from tests.realtime_runs import netns_available, run_in_netns

ROOT = Path(__file__).resolve().parents[2]
HVSC = ROOT / "tests" / "examples" / "misbehaving_hvsc.py"

pytestmark = [pytest.mark.slow, pytest.mark.realtime,
              pytest.mark.skipif(not netns_available(), reason="needs `unshare -n` (a private network namespace)")]


def bench_with(hvsc_cmd: str, cycle: Path, tmp_path: Path, duration_s: float):
    """Run the outside HVSC, then the bench (``--without HVSC``); the bench's JSON, stderr and exit code."""
    py = shlex.quote(sys.executable)
    log = shlex.quote(str(tmp_path / "hvsc.err"))
    script = (f"{hvsc_cmd} --bus udp_multicast --channel 239.74.163.2 --duration {duration_s + 5} >{log} 2>&1 & "
              f"hvsc=$!; sleep 1; {py} -m hil.cli run conv-100kw --cycle {shlex.quote(str(cycle))} --json "
              f"--duration {duration_s} --realtime --processes --without HVSC --bus udp_multicast; rc=$?; "
              f"kill $hvsc 2>/dev/null; wait $hvsc; exit $rc")
    proc = run_in_netns(script, 180, cwd=ROOT)
    return json.loads(proc.stdout), proc.stderr, proc.returncode


def test_a_broken_crc_fails_the_dut_and_the_plant_never_runs_away(tmp_path, launch_cycle):
    result, err, rc = bench_with(f"{shlex.quote(sys.executable)} {HVSC} --misbehave crc", launch_cycle, tmp_path, 8)
    assert rc == DUT_FAILURE, err
    dut = result["dut"]
    hvsc = dut["nodes"]["HVSC"]
    assert hvsc["rejected"]["crc_errors"] == hvsc["frames_received"] > 1000, hvsc
    causes = {(r["node"], r["cause"]) for r in hvsc["reactions"]}
    assert {("ECM", "crc_errors"), ("VDS", "crc_errors")} <= causes
    assert dut["max_above_trace_kph"] < 5.0
    assert "hil: error: the device under test failed: HVSC: " in err


@pytest.mark.parametrize("mode, cause", [("counter", "stale_counter"), ("dlc", "length_errors"),
                                         ("range", "out_of_range")])
def test_each_broken_frame_is_rejected_by_its_reason(tmp_path, launch_cycle, mode, cause):
    result, err, rc = bench_with(f"{shlex.quote(sys.executable)} {HVSC} --misbehave {mode}", launch_cycle, tmp_path, 4)
    assert rc == DUT_FAILURE, err
    hvsc = result["dut"]["nodes"]["HVSC"]
    assert hvsc["rejected"].get(cause, 0) > 300, hvsc["rejected"]
    assert any(r["node"] == "ECM" and r["cause"] == cause for r in hvsc["reactions"]), hvsc["reactions"]


def test_an_outside_hvsc_killed_at_10_s_is_a_silence_at_10_s(tmp_path, launch_cycle):
    result, err, rc = bench_with(f"{shlex.quote(sys.executable)} {HVSC} --misbehave die=10", launch_cycle, tmp_path, 14)
    assert rc == DUT_FAILURE, err
    hvsc = result["dut"]["nodes"]["HVSC"]
    silent = [r for r in hvsc["reactions"] if r["cause"] == "silent" and not r["stall"]]
    assert silent, hvsc["reactions"]
    assert {r["node"] for r in silent} == {"ECM", "VDS"}
    for r in silent:  # the last frame at 10 s, the reaction one timeout (3 cycle times) later
        assert r["last_valid_s"] == pytest.approx(10.0, abs=0.03) and r["end_s"] is None, r
        assert r["start_s"] - r["last_valid_s"] == pytest.approx(0.03, abs=0.011), r
    silence = hvsc["longest_silence"]
    assert silence["from_s"] == pytest.approx(10.0, abs=0.03) and silence["s"] == pytest.approx(4.0, abs=0.05)
    assert result["dut"]["max_above_trace_kph"] < 5.0


def test_an_outside_hvsc_whose_frames_come_late_trips_the_plant_each_time(tmp_path, launch_cycle):
    """From 3 s on, every tenth tick of the outside HVSC stalls 80 ms: each gap is a silence longer than
    the 30 ms timeout, so the ECM drops to idle torque until two frames in sequence return."""
    result, err, rc = bench_with(f"{shlex.quote(sys.executable)} {HVSC} --misbehave late=3", launch_cycle, tmp_path, 6)
    assert rc == DUT_FAILURE, err
    hvsc = result["dut"]["nodes"]["HVSC"]
    late = [r for r in hvsc["reactions"] if r["node"] == "ECM" and r["cause"] == "silent" and not r["stall"]]
    assert len(late) >= 20, hvsc["reactions"]  # 30 stalls in 3 s; a machine stall may cover a few
    assert min(r["start_s"] for r in late) >= 3.0 and all(r["end_s"] is not None for r in late[:-1])
    assert all(r["start_s"] - r["last_valid_s"] >= 0.03 - 0.011 for r in late)
    assert hvsc["longest_silence"]["s"] >= 0.08 and hvsc["rejected"] == {}
    assert result["dut"]["max_above_trace_kph"] < 5.0


def test_an_outside_hvsc_that_babbles_is_a_foreign_sender(tmp_path, launch_cycle):
    """From 2 s on the outside HVSC also floods id 0x000 (not in the DBC), 1000 frames a second: over
    udp_multicast nothing arbitrates, so no command is starved and the plant does not react, but the
    bench's recorder counts the flood and the verdict fails the DUT."""
    result, err, rc = bench_with(f"{shlex.quote(sys.executable)} {HVSC} --misbehave babble=2", launch_cycle, tmp_path, 4)
    assert rc == DUT_FAILURE, err
    dut = result["dut"]
    [flood] = dut["foreign_senders"]
    assert (flood["frame_id"], flood["message"], flood["expected"]) == ("0x000", None, False)
    assert 1500 <= flood["frames"] <= 2100 and 1.95 <= flood["first_s"] <= 2.1, flood
    assert dut["failures"] == [next(f for f in dut["failures"] if f.startswith("foreign sender: "))], dut["failures"]
    assert "a node babbles, or another network is on the channel" in dut["failures"][0]
