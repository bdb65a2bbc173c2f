"""benchmarks/lockstep.py: its frame schedule is the bench's, frame by frame (phases included)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from hil.cycles import load_cycle
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.lockstep import LockstepRun
from hil.vehicles import load_vehicle

ROOT = Path(__file__).resolve().parents[2]


def _benchmark():
    spec = importlib.util.spec_from_file_location("lockstep_benchmark", ROOT / "benchmarks" / "lockstep.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _recorded(network: Network, ecus, duration_s: float) -> list[str]:
    run, names = LockstepRun(network, ecus), list[str]()
    run.add_listener(lambda msg: names.append(network.by_id[msg.arbitration_id].name))
    run.run(duration_s)
    run.close()
    return names


@pytest.mark.parametrize("vehicle", ["glider", "conv-100kw"])
@pytest.mark.parametrize("duration_s", [0.0, 1.0, 1.005, 1.093])
def test_schedule_is_the_recorded_run(vehicle, duration_s):
    """Nodes wake at their phase (ECM 2 ms, DRIVER 8 ms, ...): a tick's frames go out by phase, and the last
    tick carries only what is due by the run's end."""
    bench, network = _benchmark(), Network.from_file(DBC_DEFAULT)
    v, cycle = load_vehicle(vehicle), load_cycle("udds")
    schedule = bench.build_schedule(network, bench.bench_ecus(v, network, cycle), duration_s)
    recorded = _recorded(network, bench.bench_ecus(v, network, cycle), duration_s)
    assert len(schedule) == round(duration_s * 1000) // 10 + 1
    assert [n for row in schedule for n in row] == recorded


def test_schedule_follows_the_dbc_phases():
    """The phases come from the network (``GenMsgStartDelayTime``): with every node at 0 the tick is in run
    order and the last tick is whole."""
    bench, network = _benchmark(), Network.from_file(DBC_DEFAULT)
    v, cycle = load_vehicle("glider"), load_cycle("udds")
    ecus = bench.bench_ecus(v, network, cycle)
    phased = bench.build_schedule(network, ecus, 0.1)
    assert phased[0][0].startswith("HVSC_") and phased[0][-1] == "DRIVER_Status"  # DRIVER: first ECU, 8 ms
    network.phases = dict.fromkeys(network.phases, 0)
    flat = bench.build_schedule(network, ecus, 0.1)
    assert flat[0] == tuple(n for e in ecus for n in e.tx) and flat[0][0] == "DRIVER_Pedals"
    assert sum(map(len, flat)) > sum(map(len, phased))
