"""The glider over CAN on the three cycles: zero trace misses, wheel energy as the backward table."""

import contextlib
import io
import json
import re
from collections import defaultdict

import pytest

from hil.cli import main
from hil.network import Network
from hil.paths import DBC_DEFAULT

CYCLES = ("udds", "hwfet", "us06")
LINE = re.compile(r"^\((\d+)\.(\d{6})\) can0 ([0-9A-F]{3})#([0-9A-F]{16})$")


def cli_json(*args):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main([str(a) for a in args]) == 0
    return json.loads(out.getvalue())


@pytest.fixture(scope="module")
def table():
    return cli_json("table", "glider", "--json")


@pytest.fixture(scope="module")
def udds_logged(tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "udds.log"
    return cli_json("run", "glider", "--cycle", "udds", "--json", "--log", path), path


#: every cycle is a full-cycle run (the US06's also needs the logged UDDS), so slow: the quick tier keeps the
#: results contract through the short runs of the other CLI tests
@pytest.fixture(scope="module", params=[pytest.param(c, marks=pytest.mark.slow) for c in CYCLES])
def run(request, udds_logged):
    return udds_logged[0] if request.param == "udds" else cli_json("run", "glider", "--cycle", request.param, "--json")


def test_results_contract(run):
    assert set(run) >= {"vehicle", "cycle", "mode", "metrics", "trace_misses", "timing"}
    assert run["vehicle"] == "glider" and run["mode"] == "lockstep"
    assert set(run["metrics"]) >= {"distance_km", "net_tractive_wh_per_km", "positive_wh_per_km", "braking_wh_per_km"}
    assert set(run["timing"]) >= {"frames", "frames_rejected", "wall_s", "realtime_factor"}
    assert run["timing"]["frames_rejected"] == 0 and run["timing"]["counter_gaps"] == 0


def test_no_trace_misses(run):
    assert run["trace_misses"] == 0


def test_forward_net_wheel_energy_matches_the_backward_table(run, table):
    ours = run["metrics"]["net_tractive_wh_per_km"]
    assert ours == pytest.approx(table[run["cycle"]]["net_tractive_wh_per_km"], rel=0.01)
    assert run["metrics"]["distance_km"] == pytest.approx(table[run["cycle"]]["distance_km"], rel=0.005)


@pytest.mark.slow
def test_log_has_every_frame_of_every_transmitter_for_the_whole_cycle(udds_logged):
    result, path = udds_logged
    network = Network.from_file(DBC_DEFAULT)
    stamps = defaultdict(list)
    counters = defaultdict(list)
    lines = path.read_text().splitlines()
    for line in lines:
        m = LINE.match(line)
        assert m, line
        frame_id = int(m[3], 16)
        stamps[frame_id].append(int(m[1]) * 1_000_000 + int(m[2]))
        counter_byte = bytes.fromhex(m[4])[6]
        counters[frame_id].append(counter_byte & 0x0F)
    assert len(lines) == result["timing"]["frames"]
    n_ticks = 1369 * 100 + 1  # ticks 0 .. 1369 s at 10 ms
    ten_ms = [m for m in network.by_name.values() if m.cycle_time_ns == 10_000_000 and m.frame_id in stamps]
    assert {m.name for m in ten_ms} >= {"DRIVER_Pedals", "HVSC_MotorCmd", "HVSC_BrakeCmd", "MCU_Status",
                                         "MCU_Limits", "VDS_Status"}
    for m in network.by_name.values():
        if m.frame_id not in stamps:
            continue
        period_us = m.cycle_time_ns // 1000
        phase_us = network.phases[m.senders[0]] // 1000  # each node sends at its phase into the period
        expected = list(range(phase_us, 1369 * 1_000_000 + 1, period_us))
        assert stamps[m.frame_id] == expected, m.name
        assert counters[m.frame_id] == [k % 16 for k in range(len(expected))], m.name
    assert len(stamps[network.message("DRIVER_Pedals").frame_id]) == n_ticks - 1  # none 8 ms after the end
    assert len(stamps[network.message("HVSC_MotorCmd").frame_id]) == n_ticks


@pytest.mark.slow
def test_two_logged_runs_are_byte_identical(udds_logged, tmp_path):
    second = tmp_path / "again.log"
    cli_json("run", "glider", "--cycle", "udds", "--json", "--log", second)
    assert second.read_bytes() == udds_logged[1].read_bytes()
