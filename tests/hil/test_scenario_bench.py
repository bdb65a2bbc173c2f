"""The scenario bench without pytest's fixtures: the pedal script, the frame log and the run-once bench."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import can
import pytest

import hil.scenario_bench as scenario_bench
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.scenario_bench import FrameLog, HilBench, PedalScript


@pytest.fixture(scope="module")
def network() -> Network:
    return Network.from_file(DBC_DEFAULT)


def test_the_pedal_script_interpolates_steps_and_holds():
    script = PedalScript([(1.0, 0.0, 20.0), (3.0, 40.0, 0.0), (3.0, 80.0, 0.0)])
    assert script.at(0.0) == (0.0, 20.0)            # before the first point: the first point's
    assert script.at(2.0) == pytest.approx((20.0, 10.0))
    assert script.at(3.0) == (80.0, 0.0)            # two points at 3 s: a step
    assert script.at(9.0) == (80.0, 0.0)            # held after the last
    out = script.step(2.0, {})["DRIVER_Pedals"]
    assert out["AccelPedalPos"] == pytest.approx(20.0) and out["PedalValid"] == 1


@pytest.mark.parametrize("points", [[], [(2.0, 0.0, 0.0), (1.0, 0.0, 0.0)]])
def test_the_pedal_script_refuses_points_out_of_order(points):
    with pytest.raises(ValueError, match="time order"):
        PedalScript(points)


def test_the_frame_log_decodes_only_good_frames(network):
    log = FrameLog(network)
    msg = network.message("DRIVER_Pedals")
    good = msg.codec.encode({**msg.start_values, "AccelPedalPos": 25.0}, 0)
    bad = bytes([good[0] ^ 0xFF]) + bytes(good[1:])  # the CRC no longer matches
    for t, data in ((0.01, good), (0.02, bad), (0.03, good)):
        log(can.Message(arbitration_id=msg.frame_id, data=data, timestamp=t, is_extended_id=msg.is_extended_id))
    times, values = log.decoded("DRIVER_Pedals")
    assert times == [0.01, 0.03] and values[0]["AccelPedalPos"] == pytest.approx(25.0)
    assert log.instants() == [0.01, 0.02, 0.03] and len(log.data[msg.frame_id]) == 3


def test_the_bench_runs_once_and_answers_from_its_frames(network):
    bench = HilBench(network)
    with pytest.raises(RuntimeError, match="load"):
        bench.run()
    with pytest.raises(ValueError, match="a cycle or pedals"):
        bench.load("glider")
    bench.load("glider", pedals=[(0.0, 50.0, 0.0), (1.0, 50.0, 0.0)])
    result = bench.run()
    assert bench.run() is result and bench.result is result
    assert bench.signal("DRIVER_Pedals.AccelPedalPos", at_s=0.5) == pytest.approx(50.0)
    times, values = bench.series("DRIVER_Pedals.AccelPedalPos")
    assert 0.0 <= times[0] < 0.01 and 0.99 < times[-1] <= 1.0 and set(values) == {50.0}  # the 1 s script
    with pytest.raises(RuntimeError, match="has run already"):
        bench.load("glider", pedals=[(0.0, 0.0, 0.0)])
    with pytest.raises(KeyError, match="Message.Signal"):
        bench.signal("DRIVER_Pedals.NoSuchSignal")


def test_the_bench_needs_no_pytest():
    tree = ast.parse(Path(scenario_bench.__file__).read_text())
    roots = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    roots |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert "pytest" not in roots
    code = "import sys; import hil.scenario_bench; print('pytest' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip() == "False"
