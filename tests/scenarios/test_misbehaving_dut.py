"""A misbehaving DUT in lockstep, driven by faults on the HVSC's own frames: the plant reacts as a
production ECU would, the verdict lists it, and an injected fault is expected, not a failure."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hil.cycles import load_cycle, truncate
from hil.faults import fault_specs
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.runner import run_lockstep
from hil.vehicles import load_vehicle

ROOT = Path(__file__).resolve().parents[2]
NET = Network.from_file(DBC_DEFAULT)


def run(vehicle: str, fault: str, duration_s: float = 40.0):
    cycle = truncate(load_cycle("udds"), duration_s)
    return run_lockstep(load_vehicle(vehicle), cycle, NET, faults=fault_specs([fault], [], NET))


def test_the_mcu_drops_its_torque_when_the_motor_command_stops():
    """The issue's run: the MCU reacts 3 cycle times after the last good command, the car never runs
    ahead of the trace, and the fault report names the reaction."""
    result = run("glider", "drop:HVSC_MotorCmd@8s+20s")
    (r,) = result.dut["nodes"]["HVSC"]["reactions"]
    assert (r["node"], r["message"], r["cause"]) == ("MCU", "HVSC_MotorCmd", "silent")
    assert r["start_s"] - r["last_valid_s"] == pytest.approx(0.03, abs=1e-9)  # 3 × 10 ms
    assert 7.98 <= r["last_valid_s"] < 8.0 and r["end_s"] == pytest.approx(28.0, abs=0.02)
    h = result.history
    t = h["t_s"]
    above = (h["VDS.speed_m_per_s"] - h["DRIVER.cycle_speed_m_per_s"]) * 3.6
    assert above.max() < 5.0 and result.dut["max_above_trace_kph"] == pytest.approx(above.max(), abs=1e-3)
    coasting = (t > r["start_s"] + 0.05) & (t < 27.9)
    assert np.all(np.diff(h["VDS.speed_m_per_s"][coasting]) <= 1e-9)  # no torque: the car only slows
    fault = result.faults[0]
    assert fault["plant_reactions"][0]["reaction"] == "torque ramps to zero"
    assert fault["plant_reactions"][0]["after_ms"] == pytest.approx(22.0)
    assert not result.dut["failed"]  # the fault was injected: expected


@pytest.mark.parametrize("fault, node, cause", [
    ("corrupt:HVSC_MotorCmd@5s+2s", "MCU", "crc_errors"),
    ("freeze:HVSC_MotorCmd@5s+2s", "MCU", "stale_counter"),
    ("range:HVSC_MotorCmd.MotorTorqueReq@5s+2s", "MCU", "out_of_range"),
    ("delay:HVSC_MotorCmd@5s+2s,by=50ms", "MCU", "silent"),
    ("babble:HVSC@5s+2s", "MCU", "silent"),
    ("corrupt:HVSC_BrakeCmd@5s+2s", "VDS", "crc_errors"),
])
def test_each_misbehaviour_gives_its_reaction_and_verdict(fault, node, cause):
    result = run("glider", fault, 12.0)
    reactions = [r for r in result.dut["nodes"]["HVSC"]["reactions"] if r["node"] == node]
    assert reactions and reactions[0]["cause"] == cause and reactions[0]["expected"]
    assert 5.0 < reactions[0]["start_s"] <= 5.0 + 0.03 + 0.01 + 0.05  # one timeout (+ the delay)
    assert reactions[0]["end_s"] is not None and reactions[0]["end_s"] < 7.2  # it recovers
    assert not result.dut["failed"]


def test_the_friction_brakes_follow_the_pedal_without_a_brake_command():
    result = run("conv-100kw", "drop:HVSC_BrakeCmd@20s+20s", 45.0)
    h = result.history
    window = (h["t_s"] > 20.1) & (h["t_s"] < 39.9)
    assert h["VDS.brake_j"][window][-1] > h["VDS.brake_j"][window][0]  # braking went on: from the pedal
    assert result.dut["max_above_trace_kph"] < 5.0


def test_a_clean_run_has_a_clean_verdict_and_the_cli_prints_it():
    proc = subprocess.run([sys.executable, "-m", "hil.cli", "run", "conv-100kw", "--cycle", "udds", "--duration",
                           "20", "--json"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    dut = json.loads(proc.stdout)["dut"]
    hvsc = dut["nodes"]["HVSC"]
    assert not dut["failed"] and hvsc["reactions"] == [] and hvsc["rejected"] == {}
    assert hvsc["longest_silence"]["s"] <= 0.01 + 1e-9
    proc = subprocess.run([sys.executable, "-m", "hil.cli", "run", "glider", "--cycle", "udds", "--duration", "3"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "DUT HVSC: " in proc.stderr and "0 plant reaction(s)" in proc.stderr
