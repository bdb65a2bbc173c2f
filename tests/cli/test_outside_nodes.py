"""Real-time runs in several processes with nodes left outside (``--without``): a node that never
speaks is named and the timing kept; an outside ``hil ecu`` stops with the bench and reports.
Each test runs in a private network namespace, multicast on its own loopback."""

import json
import shlex
import sys
from pathlib import Path

import pytest

from hil.dut import DUT_FAILURE

from tests.realtime_runs import bench_json, netns_available, run_in_netns

ROOT = Path(__file__).resolve().parents[2]
PY = shlex.quote(sys.executable)

pytestmark = [pytest.mark.slow, pytest.mark.realtime,
              pytest.mark.skipif(not netns_available(), reason="needs `unshare -n` (a private network namespace)")]


def _in_netns(script: str, timeout_s: float = 120):
    return run_in_netns(script, timeout_s, cwd=ROOT)


def test_a_node_that_sends_nothing_is_named_and_the_timing_kept(launch_cycle):
    proc = _in_netns(f"{PY} -m hil.cli run conv-100kw --cycle {shlex.quote(str(launch_cycle))} --json "
                     "--realtime --processes --without HVSC --bus udp_multicast --duration 3")
    assert proc.returncode == DUT_FAILURE, proc.stderr  # a silent DUT: the plant reacted
    assert "no frames from HVSC reached the bench" in proc.stderr and "Traceback" not in proc.stderr
    result = json.loads(proc.stdout)
    assert result["silent_nodes"] == ["HVSC"]
    reactions = result["dut"]["nodes"]["HVSC"]["reactions"]
    assert {r["node"] for r in reactions} == {"ECM", "VDS"} and {r["cause"] for r in reactions} == {"silent"}
    assert result["timing"]["processes"] == 5 and result["timing"]["frames_received"] > 0
    assert any("HVSC ran outside" in n for n in result["notes"])


def test_an_outside_ecu_stops_with_the_bench_and_writes_its_report(tmp_path, launch_cycle):
    report = tmp_path / "ecm.json"
    cycle = shlex.quote(str(launch_cycle))
    script = (f"{PY} -m hil.cli ecu ECM --vehicle conv-100kw --cycle {cycle} --bus udp_multicast "
              f"--report {shlex.quote(str(report))} >/dev/null & ecm=$!; sleep 1; "
              f"{PY} -m hil.cli run conv-100kw --cycle {cycle} --json --realtime --processes --without ECM "
              "--bus udp_multicast --duration 4; rc=$?; end=$(date +%s.%N); wait $ecm; ecm_rc=$?; "
              "echo \"ecm $ecm_rc after $(echo \"$(date +%s.%N) - $end\" | bc)\" >&2; exit $rc")
    proc = _in_netns(script)
    result = bench_json(proc)
    assert result["metrics"]["distance_km"] > 0 and result["metrics"]["fuel_wh_per_km"] is None
    assert any("ECM ran outside" in n for n in result["notes"]) and "silent_nodes" not in result
    line = next(ln for ln in proc.stderr.splitlines() if ln.startswith("ecm "))
    ecm_rc, after_s = int(line.split()[1]), float(line.split()[3])
    assert ecm_rc == 0 and after_s < 2.0, line  # the cycle is 16 s: it stopped with the bench, not at its end
    assert json.loads(report.read_text())["timing"]["wall_s"] < 10.0


def test_sigterm_writes_the_report(tmp_path, launch_cycle):
    """Whether its run has started by then or not (the bench's processes take a while to spawn)."""
    report, out = tmp_path / "drv.json", tmp_path / "drv.out"
    cycle = shlex.quote(str(launch_cycle))
    script = (f"{PY} -m hil.cli ecu DRIVER --vehicle conv-100kw --cycle {cycle} --bus udp_multicast "
              f"--report {shlex.quote(str(report))} >{shlex.quote(str(out))} & drv=$!; "
              f"until grep -q READY {shlex.quote(str(out))}; do sleep 0.1; done; "
              f"({PY} -m hil.cli run conv-100kw --cycle {cycle} --json --realtime --processes --without DRIVER "
              "--bus udp_multicast --duration 12 >/dev/null 2>&1 &); sleep 6; kill -TERM $drv; wait $drv")
    proc = _in_netns(script)
    assert proc.returncode == 0, proc.stderr  # not 143: the signal ended the run, not the process
    assert "history" in json.loads(report.read_text())


def test_the_progress_of_a_run_in_processes_advances(launch_cycle):
    script = f"""{PY} -c '
from hil.cycles import load_cycle
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.ecu_process import EcuRun
from hil.runtime.runner import run_processes
from hil.vehicles import load_vehicle
seen = []
cycle = "{launch_cycle}"
run_processes(load_vehicle("glider"), load_cycle(cycle), Network.from_file(DBC_DEFAULT), "udp_multicast",
              "239.74.163.2", 3.0, EcuRun("glider", cycle=cycle), progress=seen.append)
print(max(seen))
'"""
    proc = _in_netns(script)
    assert proc.returncode == 0, proc.stderr
    assert float(proc.stdout.split()[-1]) > 2.5  # seconds of the run reached, not stuck at 0


def test_an_outside_hvsc_stopped_by_sigterm_says_it_left(tmp_path, launch_cycle):
    """SIGTERM 3 s into the bench's run: the outside HVSC sends NODE_Leave as it stops, and the verdict
    shows it left then, beside the plant's reactions to its silence from that time."""
    out = tmp_path / "hvsc.out"
    cycle = shlex.quote(str(launch_cycle))
    script = (f"{PY} -m hil.cli ecu HVSC --vehicle conv-100kw --cycle {cycle} --bus udp_multicast "
              f">{shlex.quote(str(out))} & hvsc=$!; until grep -q READY {shlex.quote(str(out))}; do sleep 0.1; done; "
              f"({PY} -m hil.cli run conv-100kw --cycle {cycle} --json --realtime --processes --without HVSC "
              f"--bus udp_multicast --duration 6 > {shlex.quote(str(tmp_path / 'bench.json'))}; "
              f"echo $? > {shlex.quote(str(tmp_path / 'bench.rc'))}) & bench=$!; "
              "sleep 4; kill -TERM $hvsc; wait $hvsc; wait $bench")
    proc = _in_netns(script)
    assert proc.returncode == 0, proc.stderr
    assert int((tmp_path / "bench.rc").read_text()) == DUT_FAILURE, proc.stderr
    hvsc = json.loads((tmp_path / "bench.json").read_text())["dut"]["nodes"]["HVSC"]
    left = hvsc["left"]
    assert left["reason"] == "SIGTERM" and 1.0 < left["t_s"] < 5.5, left
    silent = [r for r in hvsc["reactions"] if r["cause"] == "silent" and r["end_s"] is None]
    assert {r["node"] for r in silent} == {"ECM", "VDS"}, hvsc["reactions"]
    for r in silent:  # its last frames came just before it said it left
        assert r["last_valid_s"] == pytest.approx(left["t_s"], abs=0.05), (r, left)
