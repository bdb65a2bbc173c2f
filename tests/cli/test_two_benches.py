"""One bench to a channel: two real-time benches started on one udp_multicast group, in a private
network namespace. The later one stops before its run with a one-line error; two started together
each report the other as a foreign sender (or, if one was running by the time the other listened, the
other stops). Neither exits 0 with results the other one spoiled."""

import json
import shlex
import sys
from pathlib import Path

import pytest

from hil.cli import EXIT_BAD_INPUT
from hil.dut import DUT_FAILURE

from tests.realtime_runs import netns_available, run_in_netns

ROOT = Path(__file__).resolve().parents[2]
PY = shlex.quote(sys.executable)
RUN = f"{PY} -m hil.cli run glider --cycle udds --duration 3 --realtime --bus udp_multicast --json"
ERROR = "hil: error: another bench is on udp_multicast:239.74.163.2: "

pytestmark = [pytest.mark.slow, pytest.mark.realtime,
              pytest.mark.skipif(not netns_available(), reason="needs `unshare -n` (a private network namespace)")]


def _two_benches(tmp_path: Path, gap_s: float) -> list[tuple[int, str, str]]:
    """Bench 1, then bench 2 ``gap_s`` later, on the default group: each one's exit code, JSON, stderr."""
    out = [tmp_path / f"b{i}" for i in (1, 2)]
    script = (f"{RUN} > {out[0]}.json 2> {out[0]}.err & one=$!; sleep {gap_s}; "
              f"{RUN} > {out[1]}.json 2> {out[1]}.err; echo $? > {out[1]}.rc; wait $one; echo $? > {out[0]}.rc")
    proc = run_in_netns(script, 120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    return [(int(Path(f"{o}.rc").read_text()), Path(f"{o}.json").read_text(), Path(f"{o}.err").read_text())
            for o in out]


def _refused(rc: int, stdout: str, stderr: str) -> bool:
    """Stopped before its run: exit 2, one error line, no results."""
    lines = stderr.strip().splitlines()
    return rc == EXIT_BAD_INPUT and stdout == "" and len(lines) == 1 and lines[0].startswith(ERROR)


def _reported(rc: int, stdout: str, stderr: str) -> bool:
    """Ran, and its DUT verdict names the other bench's frames of its own messages."""
    if rc != DUT_FAILURE or "Traceback" in stderr:
        return False
    dut = json.loads(stdout)["dut"]
    return dut["failed"] and {"BENCH_Control", "VDS_Status"} <= {f["message"] for f in dut["foreign_senders"]}


def test_a_bench_started_beside_a_running_one_stops_before_its_run(tmp_path):
    (rc1, out1, err1), second = _two_benches(tmp_path, 1.0)
    assert _refused(*second), second
    assert rc1 in (0, 1) and "Traceback" not in err1, err1  # 1: deadline misses alone (tests/realtime_runs.py)
    assert json.loads(out1)["dut"]["foreign_senders"] == []  # the second one only listened


def _clean(rc: int, stdout: str, stderr: str) -> bool:
    """Ran alone: exit 0 (or 1 for deadline misses alone), no foreign sender."""
    return rc in (0, 1) and "Traceback" not in stderr and json.loads(stdout)["dut"]["foreign_senders"] == []


def test_two_benches_started_together_never_both_run_unwarned(tmp_path):
    """Both run and both report the other; or one was already running when the other listened, which
    then stopped, and the one that ran had the channel to itself."""
    outcomes = []
    for rc, out, err in _two_benches(tmp_path, 0.0):
        kind = "refused" if _refused(rc, out, err) else "reported" if _reported(rc, out, err) else \
            "clean" if _clean(rc, out, err) else f"unexpected: exit {rc}, {err[-600:]}"
        outcomes.append(kind)
    assert sorted(outcomes) in (["reported", "reported"], ["clean", "refused"]), outcomes
