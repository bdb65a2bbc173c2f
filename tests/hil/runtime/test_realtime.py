"""Real-time runs: wall-clock pacing over python-can buses, the same physics as lockstep, clear bus errors."""

import json
import subprocess
import sys

import pytest

from hil.runtime.clock import WallClock
from tests.realtime_runs import bench_json, in_netns, netns_available


def hil_json(*args, netns=False):
    """The JSON of ``hil ARGS``: a real-time run may exit 1 for misses no stall explains
    (tests/realtime_runs.py); anything else must exit 0."""
    cmd = [sys.executable, "-m", "hil.cli", *map(str, args)]
    if netns:  # a private network namespace: udp_multicast stays on its own loopback
        cmd = in_netns(*cmd)
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if "--realtime" in cmd:
        return bench_json(proc)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.realtime
def test_sleep_until_never_wakes_early():
    clock = WallClock()
    for k in range(1, 20):
        late = clock.sleep_until(k * 2_000_000)
        assert late >= 0 and clock.now_ns() >= k * 2_000_000


class _Sender:
    """Sends one 10 ms message with the tick it is at."""

    period_s, rx = 0.01, {}

    def __init__(self, node, message, signal):
        self.node, self.tx, self._out = node, {message: (signal,)}, {message: {signal: 0.0}}

    def step(self, t_s, rx):
        return self._out


@pytest.mark.realtime
def test_a_realtime_run_wakes_each_node_at_its_phase(network):
    import os
    import statistics

    import can

    from hil.runtime.realtime import RealtimeRun

    channel = f"phases-{os.getpid()}"
    ecus = [_Sender("DRIVER", "DRIVER_Pedals", "AccelPedalPos"), _Sender("HVSC", "HVSC_MotorCmd", "MotorTorqueReq")]
    frames = []
    with RealtimeRun(network, ecus, lambda node, ids: can.Bus(interface="virtual", channel=channel),
                     record=True) as run:
        run.add_listener(frames.append)
        run.run(0.3)
    ids = network.message("DRIVER_Pedals").frame_id, network.message("HVSC_MotorCmd").frame_id
    pedals, cmds = ([m.timestamp for m in frames if m.arbitration_id == i] for i in ids)
    assert len(cmds) == 31 and len(pedals) == 30  # none after the run's end (300 ms)
    # HVSC wakes at the tick (0 ms), DRIVER 8 ms into it (dbc/powertrain.dbc)
    assert statistics.median(p - c for p, c in zip(pedals, cmds)) == pytest.approx(0.008, abs=0.001)


SEGMENT_S = 16  # the `launch_cycle` of tests/conftest.py: 1600 ticks


@pytest.fixture(scope="module")
def lockstep_segment(launch_cycle):
    return hil_json("run", "conv-100kw", "--cycle", launch_cycle, "--json")


@pytest.mark.slow
@pytest.mark.realtime
@pytest.mark.skipif(not netns_available(), reason="needs `unshare -n` (a private network namespace)")
def test_udp_multicast_in_a_netns_matches_lockstep(launch_cycle, lockstep_segment):
    rt = hil_json("run", "conv-100kw", "--cycle", launch_cycle, "--json",
                  "--realtime", "--bus", "udp_multicast", netns=True)
    assert rt["mode"] == "realtime" and rt["timing"]["bus"] == "udp_multicast:239.74.163.2"
    assert rt["trace_misses"] == 0 and rt["timing"]["frames_lost"] == 0 and rt["timing"]["frames_rejected"] == 0
    for key in ("fuel_wh_per_km", "distance_km"):
        assert rt["metrics"][key] == pytest.approx(lockstep_segment["metrics"][key], rel=0.01)
    pedals = rt["timing"]["messages"]["DRIVER_Pedals"]
    # DRIVER runs 8 ms into each tick: none after the run's end, so one less than the ticks
    assert pedals["count"] == SEGMENT_S * 100 and pedals["mean_period_ms"] == pytest.approx(10.0, rel=0.01)


@pytest.mark.slow
@pytest.mark.realtime
def test_virtual_bus_realtime_run_reports_timing(launch_cycle, lockstep_segment):
    rt = hil_json("run", "conv-100kw", "--cycle", launch_cycle, "--json", "--realtime", "--bus", "virtual")
    timing = rt["timing"]
    assert {"messages", "deadline_misses", "frames_lost", "wall_s", "realtime_factor"} <= set(timing)
    assert timing["wall_s"] == pytest.approx(SEGMENT_S, rel=0.05)
    # conv-100kw: 7 eight-byte frames per 10 ms + 5 per 100 ms, 135 bits each at worst case, over 500 kbit/s
    assert timing["bus_load_pct"] == pytest.approx((700 + 50) * 135 / 500000 * 100, rel=0.02)
    assert rt["metrics"]["distance_km"] == pytest.approx(lockstep_segment["metrics"]["distance_km"], rel=0.01)


@pytest.mark.parametrize("args,fragment", [
    (["--bus", "nosuch"], "unknown bus 'nosuch'"),
    (["--bus", "socketcan", "--channel", "vcan9"], "cannot open bus socketcan:vcan9"),
    (["--duration", "-3"], "--duration -3: expected a positive number"),
])
def test_bad_bus_options(hil, args, fragment):
    result = hil("run", "glider", "--cycle", "udds", "--realtime", *args)
    assert result.code == 2 and fragment in result.err and "Traceback" not in result.err, result.err


@pytest.mark.slow
@pytest.mark.realtime
@pytest.mark.skipif(not netns_available(), reason="needs `unshare -n` (a private network namespace)")
def test_every_ecu_its_own_process_over_udp_multicast(launch_cycle, lockstep_segment, tmp_path):
    log = tmp_path / "rt.log"
    rt = hil_json("run", "conv-100kw", "--cycle", launch_cycle, "--json", "--realtime",
                  "--processes", "--bus", "udp_multicast", "--log", log, netns=True)
    timing = rt["timing"]
    assert timing["processes"] == 6  # DRIVER HVSC ECM TCM VDS + this BENCH process
    assert rt["trace_misses"] == 0 and timing["frames_lost"] == 0 and timing["frames_rejected"] == 0
    for key in ("fuel_wh_per_km", "distance_km"):
        assert rt["metrics"][key] == pytest.approx(lockstep_segment["metrics"][key], rel=0.01)
    assert {"DRIVER_Pedals", "HVSC_EngineCmd", "ECM_Status", "TCM_Status", "VDS_Status"} <= set(timing["messages"])
    # the bench (the recorder) timed HVSC command → plant frame across the processes; no pair left unanswered
    engine = timing["reaction_latency"]["HVSC_EngineCmd.EngineTorqueReq -> ECM_Status.EngineTorque"]
    brake = timing["reaction_latency"]["HVSC_BrakeCmd.FrictionBrakeReq -> VDS_Status.BrakeForce"]
    assert engine["events"] > 500 and brake["events"] > 100
    assert 0 < engine["p50_ms"] <= engine["p99_ms"] <= engine["max_ms"]
    # one value each, not two: the plant node's phase after the HVSC's (ECM 2 ms, VDS 6 ms), less the time
    # the HVSC takes to step and send (about 0.5 ms to the engine command, 1.2 ms to the brake command)
    for entry, designed_ms in ((engine, 2.0), (brake, 6.0)):
        assert designed_ms - 1.5 < entry["p50_ms"] <= designed_ms + 0.5 and entry["p99_ms"] - entry["p50_ms"] <= 1.0
    assert engine["unanswered"] <= 1 and brake["unanswered"] <= 1  # a change in the last tick has no answer yet
    lines = log.read_text().splitlines()
    assert len(lines) > SEGMENT_S * 100 * 7 * 0.99 and all(" can0 " in line for line in lines[:10])


@pytest.mark.parametrize("args,fragment", [
    (["--processes"], "--processes and --without need --realtime"),
    (["--realtime", "--processes", "--bus", "virtual"], "--processes needs a bus that crosses processes"),
    (["--realtime", "--processes", "--bus", "udp_multicast", "--without", "ABS"], "--without ABS: not a node"),
])
def test_bad_process_options(hil, args, fragment):
    result = hil("run", "conv-100kw", "--cycle", "udds", *args)
    assert result.code == 2 and fragment in result.err, result.err


def test_ecu_command_rejects_a_node_the_vehicle_lacks(hil):
    result = hil("ecu", "GCU", "--vehicle", "conv-100kw", "--bus", "virtual")
    assert result.code == 2 and "has no ECU 'GCU'" in result.err
