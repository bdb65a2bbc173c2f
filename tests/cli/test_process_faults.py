"""Faults in real time: ``hil run --realtime [--processes] --fault``, ``hil ecu --fault`` and ``hil gateway``.

The runs across processes go over udp_multicast in a private network namespace (multicast on its own
loopback, as in tests/cli/test_outside_nodes.py), the single-process one over the virtual bus; each
must detect each fault within one HVSC period (10 ms) of the lockstep run of the same faults. Bad
input is one clear line and exit 2, before any bus is opened.
"""

from __future__ import annotations

import contextlib
import io
import json
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from hil.cli import main
from hil.dut import DUT_FAILURE
from hil.faults.observer import READY
from tests.cli.test_faults import expect_error
from tests.realtime_runs import bench_json, netns_available, run_in_netns

ROOT = Path(__file__).resolve().parents[2]
PY = shlex.quote(sys.executable)
VEHICLE = "conv-100kw"
#: each starts 30 ms after a 100 ms slot of HVSC_Status, so a detection one HVSC period early or late is
#: still reported in the same HVSC_Status frame as in lockstep (at a slot, an ECU process that steps
#: before the HVSC in the same tick would show it in that tick's frame, 100 ms early); the bus-off
#: outlasts the 1 s of silence after which an ECU process takes the bench for stopped
FAULTS = ["drop:ECM_Status@4.03s+1s", "corrupt:ECM_Status@7.03s+0.5s", "busoff:ECM@10.03s+1.5s"]
DURATION_S = 13
HVSC_PERIOD_MS = 10.0  # the HVSC's task period (its commands' GenMsgCycleTime): the detection tolerance
DEVICE_CHANNEL = "239.74.163.3:43114"  # the gateway's device side: another port (one port carries every group)

def realtime(test):
    """Marks a test that runs the bench in real time in a private network namespace."""
    for mark in (pytest.mark.slow, pytest.mark.realtime,
                 pytest.mark.skipif(not netns_available(), reason="needs `unshare -n` (a private network namespace)")):
        test = mark(test)
    return test


def _fault_args() -> str:
    return " ".join(f"--fault={f}" for f in FAULTS)


def _in_netns(script: str, timeout_s: float = 150):
    return run_in_netns(script, timeout_s, cwd=ROOT)


@pytest.fixture(scope="module")
def lockstep(launch_cycle) -> list[dict]:
    """The reference: the same faults in a lockstep run."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["run", VEHICLE, "--cycle", str(launch_cycle), "--duration", str(DURATION_S), "--json",
                     *_fault_args().split()]) == 0
    faults = json.loads(buf.getvalue())["faults"]
    assert [f["detected_ms"] for f in faults] == [30.0, 10.0, 30.0]
    assert all(f["state"] == "SafeState" and f["reported_ms"] is not None for f in faults)
    return faults


def _within_a_period(rt_ms, ls_ms, stall_ms: float) -> bool:
    """Within one HVSC period, and more only by the longest machine stall the bench measured (a stall
    makes a frame late on the bus, or a sender's frames fall into a fault's window late)."""
    return rt_ms is not None and abs(rt_ms - ls_ms) <= HVSC_PERIOD_MS + stall_ms + 1e-6


def _longest_stall_ms(result: dict) -> float:
    return result["timing"]["stalls"]["longest_ms"] if result["timing"].get("stalls") else 0.0


def _same_reaction(rt: dict, ls: dict, episode_codes: tuple[int, ...] = ()) -> None:
    """The same fault, the same kind of diagnosis and the safe state, about as many frames affected.

    ``episode_codes``: the codes an outside HVSC itself went through in this fault's episode (its own
    status changes, whose first the caller holds to lockstep's). The gateway reads them off
    ``HVSC_Status``, a 100 ms frame, which may carry a later one of them: in a corrupt window the E2E
    safe state can give way to the same input's timeout once late frames thin the errors in its
    window (seen 2026-12-18 under the full suite: 0x1003 for 0x2003)."""
    assert rt["fault"] == ls["fault"] and rt["state"] == ls["state"] == "SafeState", (rt, ls)
    code = rt["diag_code"]
    assert code in episode_codes or (code >> 8 == ls["diag_code"] >> 8 and code in ls["diag_codes"]), \
        (rt, ls, episode_codes)
    assert abs(rt["frames_affected"] - ls["frames_affected"]) <= 2, (rt, ls)


def _episode(changes: list, start_s: float) -> list:
    """An outside HVSC's status changes ``(t, state, diag)`` from its first one not Ready at or after
    ``start_s`` up to (not including) its return to Ready."""
    first = next(i for i, c in enumerate(changes) if c[0] >= start_s - 1e-9 and c[1] != READY)
    rest = changes[first:]
    back = next((i for i, c in enumerate(rest) if c[1] == READY), len(rest))
    return rest[:back]


@realtime
def test_faults_in_a_run_in_processes_are_detected_as_in_lockstep(lockstep, launch_cycle):
    proc = _in_netns(f"{PY} -m hil.cli run {VEHICLE} --cycle {shlex.quote(str(launch_cycle))} --json --realtime "
                     f"--processes --bus udp_multicast --duration {DURATION_S} {_fault_args()}")
    result = bench_json(proc)
    assert result["timing"]["processes"] == 6 and "silent_nodes" not in result
    stall = _longest_stall_ms(result)
    for rt, ls in zip(result["faults"], lockstep, strict=True):
        _same_reaction(rt, ls)
        assert _within_a_period(rt["detected_ms"], ls["detected_ms"], stall), (rt, ls)  # the HVSC's own view
        assert _within_a_period(rt["reported_ms"], ls["reported_ms"], stall), (rt, ls)  # HVSC_Status on the bus
        assert rt["recovered_s"] is not None


@pytest.mark.slow
@pytest.mark.realtime
def test_faults_in_a_single_process_real_time_run_are_detected_as_in_lockstep(lockstep, launch_cycle):
    """The same faults with every ECU in one process, paced by the wall clock on the virtual bus (the
    injector between the hosts and the bus, as in lockstep)."""
    proc = subprocess.run([sys.executable, "-m", "hil.cli", "run", VEHICLE, "--cycle", str(launch_cycle), "--json",
                           "--realtime", "--bus", "virtual", "--duration", str(DURATION_S), *_fault_args().split()],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    result = bench_json(proc)
    assert result["mode"] == "realtime" and "processes" not in result["timing"]
    stall = _longest_stall_ms(result)
    for rt, ls in zip(result["faults"], lockstep, strict=True):
        _same_reaction(rt, ls)
        assert _within_a_period(rt["detected_ms"], ls["detected_ms"], stall), (rt, ls)
        assert _within_a_period(rt["reported_ms"], ls["reported_ms"], stall), (rt, ls)
        assert rt["recovered_s"] is not None


def _behind_a_gateway(cycle: Path, tmp_path: Path, hvsc_args: str, gateway_args: str, bench_args: str) -> str:
    """The script of a run with `hil ecu HVSC` on the device's bus (output in tmp_path/hvsc.out), a `hil
    gateway` between it and the bench's (tmp_path/gateway.out, .err), and the bench's run; it exits with
    the bench's code, after `gateway exit N` and `hvsc exit N` lines on stderr."""
    cycle_arg, hvsc, gateway = shlex.quote(str(cycle)), tmp_path / "hvsc", tmp_path / "gateway"
    return (f"{PY} -m hil.cli ecu HVSC --vehicle {VEHICLE} --cycle {cycle_arg} --bus udp_multicast "
            f"--channel {DEVICE_CHANNEL} {hvsc_args} >{hvsc}.out 2>&1 & hvsc=$!; "
            f"{PY} -m hil.cli gateway --device-channel {DEVICE_CHANNEL} {gateway_args} >{gateway}.out "
            f"2>{gateway}.err & gw=$!; "
            f"until grep -q READY {hvsc}.out && grep -q READY {gateway}.out; do sleep 0.1; done; "
            f"{PY} -m hil.cli run {VEHICLE} --cycle {cycle_arg} --json --realtime --processes --without HVSC "
            f"--bus udp_multicast {bench_args}; rc=$?; "
            "wait $gw; echo \"gateway exit $?\" >&2; wait $hvsc; echo \"hvsc exit $?\" >&2; exit $rc")


@realtime
def test_faults_through_the_gateway_in_front_of_an_outside_hvsc(lockstep, launch_cycle, tmp_path):
    """The bench on one bus, `hil ecu HVSC` on another, the gateway between them injecting the faults."""
    hvsc, gateway = tmp_path / "hvsc", tmp_path / "gateway"
    script = _behind_a_gateway(launch_cycle, tmp_path, f"--report {hvsc}.json",
                               f"--vehicle {VEHICLE} --json {_fault_args()}", f"--duration {DURATION_S}")
    proc = _in_netns(script)
    result = bench_json(proc)
    assert "gateway exit 0" in proc.stderr and "hvsc exit 0" in proc.stderr, \
        proc.stderr + Path(f"{gateway}.err").read_text() + Path(f"{hvsc}.out").read_text()
    assert "silent_nodes" not in result and result["metrics"]["distance_km"] > 0.05  # HVSC's commands crossed
    report = json.loads(Path(f"{gateway}.out").read_text().partition("\n")[2])
    assert report["frames"]["device"]["received"] > 0 and report["frames"]["bench"]["sent"] > 0
    hvsc_report = json.loads(Path(f"{hvsc}.json").read_text())
    assert report["scheduler"] == hvsc_report["timing"]["scheduler"]  # the gateway runs as the ECUs do
    changes = hvsc_report["status_changes"]
    stall = _longest_stall_ms(result)  # the bench's canaries watch the whole machine
    for rt, ls in zip(report["faults"], lockstep, strict=True):
        # the outside HVSC's own view, from its report: its first diagnosis is lockstep's kind
        episode = _episode(changes, ls["start_s"])
        t_det, _, diag = episode[0]
        assert _within_a_period((t_det - ls["start_s"]) * 1e3, ls["detected_ms"], stall), (changes, ls)
        assert diag >> 8 == ls["diag_code"] >> 8 and diag in ls["diag_codes"], (changes, ls)
        # the gateway sees the device on the bus only: its first HVSC_Status frame not Ready
        _same_reaction(rt, ls, tuple(d for _, _, d in episode))
        assert _within_a_period(rt["detected_ms"], ls["reported_ms"], stall), (rt, ls)


@realtime
@pytest.mark.parametrize("told", [True, False], ids=["told", "not-told"])
def test_a_gateway_fault_on_the_dut_is_expected_once_the_bench_is_told(launch_cycle, tmp_path, told):
    """The gateway corrupts the outside HVSC's HVSC_EngineCmd for 0.5 s: the ECM rejects those frames and
    drops to idle torque either way; the bench told of it (`--outside-fault`) takes that for expected,
    else it fails the DUT (exit 3)."""
    fault = "corrupt:HVSC_EngineCmd@2s+0.5s"
    script = _behind_a_gateway(launch_cycle, tmp_path, "", f"--fault {fault}",
                               f"--duration 4 {'--outside-fault ' + fault if told else ''}")
    proc = _in_netns(script)
    result = json.loads(proc.stdout)
    dut = result["dut"]
    ecm = [r for r in dut["nodes"]["HVSC"]["reactions"] if r["node"] == "ECM"]
    assert ecm and ecm[0]["cause"] == "crc_errors" and 2.0 < ecm[0]["start_s"] < 2.1, dut
    assert dut["nodes"]["HVSC"]["rejected"]["crc_errors"] >= 40, dut  # 50 frames in 0.5 s
    if told:
        assert ecm[0]["expected"] and not dut["failed"] and proc.returncode in (0, 1), proc.stderr
    else:
        assert not ecm[0]["expected"] and dut["failed"] and proc.returncode == DUT_FAILURE, proc.stderr


def test_an_outside_fault_needs_a_node_outside(hil):
    expect_error(hil("run", VEHICLE, "--cycle", "udds", "--outside-fault", "corrupt:HVSC_EngineCmd@2s+0.5s"),
                 "--outside-fault names a fault injected outside the bench: it needs --without")

# bad input: one clear line, exit 2, before any bus is opened

def test_a_process_fault_with_an_unknown_message(hil):
    expect_error(hil("run", VEHICLE, "--cycle", "udds", "--realtime", "--processes", "--bus", "udp_multicast",
                     "--fault", "drop:NOSUCH@1s"), "unknown message 'NOSUCH'")


def test_a_process_fault_whose_sender_runs_outside(hil):
    expect_error(hil("run", VEHICLE, "--cycle", "udds", "--realtime", "--processes", "--bus", "udp_multicast",
                     "--without", "HVSC", "--fault", "drop:HVSC_EngineCmd@1s"),
                 "acts at HVSC, which this run does not host", "hil gateway")
    expect_error(hil("run", VEHICLE, "--cycle", "udds", "--realtime", "--processes", "--bus", "udp_multicast",
                     "--without", "ECM", "--fault", "busoff:ECM@1s"), "ECM runs outside the bench")


def test_a_process_fault_after_the_runs_end(hil):
    expect_error(hil("run", VEHICLE, "--cycle", "udds", "--realtime", "--processes", "--bus", "udp_multicast",
                     "--duration", "5", "--fault", "drop:ECM_Status@6s"), "the run ends at 5 s")


def test_an_ecu_process_takes_only_the_faults_acting_at_its_node(hil, tmp_path):
    expect_error(hil("ecu", "ECM", "--vehicle", VEHICLE, "--fault", "drop:HVSC_EngineCmd@1s"),
                 "acts at HVSC, which this run does not host (it hosts ECM)")
    scenario = tmp_path / "s.yaml"
    scenario.write_text("faults:\n  - drop:ECM_Status@1s\n  - busoff:TCM@2s\n")
    expect_error(hil("ecu", "ECM", "--vehicle", VEHICLE, "--scenario", scenario), "'busoff:TCM@2s': acts at TCM")
    expect_error(hil("ecu", "ECM", "--vehicle", VEHICLE, "--fault", "drop:ECM_Status@later"), "is not a time")


@pytest.mark.parametrize("args,fragments", [
    (["--device-channel", "239.74.163.2"], ["two sides are one bus", "udp_multicast:239.74.163.2 and"]),
    (["--device-channel", "239.74.163.3"], ["two sides are one bus", "one port carries every group"]),
    (["--bus", "socketcan", "--channel", "vcan0", "--device-channel", "vcan0"], ["two sides are one bus"]),
    (["--device-channel", "239.74.163.3:http"], ["expected GROUP:PORT with a port 1-65535"]),
    (["--device-channel", DEVICE_CHANNEL, "--fault", "drop:NOSUCH@1s"], ["unknown message 'NOSUCH'"]),
    (["--device-channel", DEVICE_CHANNEL, "--duration", "0"], ["--duration 0: expected a positive"]),
    (["--device-channel", DEVICE_CHANNEL, "--vehicle", "nosuch"], ["nosuch"]),
    (["--device-bus", "nosuch", "--device-channel", "x"], ["unknown bus 'nosuch'"]),
], ids=["same-channel", "same-port", "same-socketcan", "bad-port", "bad-spec", "bad-duration", "bad-vehicle",
        "bad-interface"])
def test_bad_gateway_input(hil, args, fragments):
    expect_error(hil("gateway", *args), *fragments)


def test_an_ecu_in_bus_off_does_not_take_the_silence_for_the_benchs_end():
    from types import SimpleNamespace

    from hil.runtime.ecu_process import BenchWatch
    clock = SimpleNamespace(t=0)
    run = SimpleNamespace(clock=SimpleNamespace(now_ns=lambda: clock.t),
                          hosts=[SimpleNamespace(stats=SimpleNamespace(accepted=0, rejected=0))])
    offline = SimpleNamespace(now=True)
    watch = BenchWatch(run, lambda: offline.now)
    for t_s in (0.5, 1.5, 2.5):  # 2.5 s without a frame, all of it in bus-off
        clock.t = int(t_s * 1e9)
        assert not watch.stopped()
    offline.now = False
    clock.t = int(3.4e9)
    assert not watch.stopped()
    clock.t = int(3.6e9)  # silent 1.1 s since the bus-off ended
    assert watch.stopped() and watch.reason == "nothing received for 1 s"


def test_an_ecu_told_so_never_takes_silence_for_the_benchs_end():
    """What the bench's children get in a run with faults (a drop of VDS_Status silences DRIVER's inputs)."""
    from types import SimpleNamespace

    from hil.runtime.ecu_process import BenchWatch
    clock = SimpleNamespace(t=0)
    run = SimpleNamespace(clock=SimpleNamespace(now_ns=lambda: clock.t),
                          hosts=[SimpleNamespace(stats=SimpleNamespace(accepted=0, rejected=0))])
    watch, default = BenchWatch(run, silent_s=0), BenchWatch(run)
    clock.t = int(30e9)
    assert not watch.stopped() and default.stopped()


def test_a_negative_bench_silence(hil):
    expect_error(hil("ecu", "ECM", "--vehicle", VEHICLE, "--bench-silent", "-1"), "--bench-silent -1: expected")
