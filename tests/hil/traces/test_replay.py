"""hil.traces.replay: a trace played into the HVSC on the one tick loop, unpaced and paced."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

import hil.traces.replay as replay_module
from hil.cycles import load_cycle, truncate
from hil.dut import verdict
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.loop import Run
from hil.supervision import command_judges
from hil.traces.replay import replay, split_trace
from hil.vehicles import load_vehicle


def _hvsc():
    ecus = load_vehicle("conv-100kw").build_ecus(truncate(load_cycle("udds"), 3.0))
    return next(e for e in ecus if e.node == "HVSC")


@pytest.fixture(scope="module")
def network() -> Network:
    return Network.from_file(DBC_DEFAULT)


def test_the_replay_runs_on_the_loop_and_its_frame_listeners_see_the_dut(monkeypatch, network, short_frames):
    seen = []

    class Instrumented(Run):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.add_listener(seen.append)

    monkeypatch.setattr(replay_module, "Run", Instrumented)
    split = split_trace(short_frames, network, "HVSC")
    run = replay(_hvsc(), network, split)
    dut_ids = {network.message(n).frame_id for n in run.outputs}
    sent = [(m.timestamp, bytes(m.data)) for m in seen if m.arbitration_id in dut_ids]
    assert sent and sorted(sent) == sorted(f for frames in run.outputs.values() for f in frames)
    assert len(seen) - len(sent) == len(split.stimulus)  # and every played frame
    assert run.outputs == split.reference  # replaying a lockstep trace into the same HVSC reproduces it


@pytest.mark.realtime  # paced by the wall clock (speed 30: 0.1 s)
def test_a_paced_replay_sends_the_same_frames_no_earlier_than_due(network, short_frames):
    split = split_trace(short_frames, network, "HVSC")
    run = replay(_hvsc(), network, split, speed=30.0)
    assert run.outputs == replay(_hvsc(), network, split).outputs == split.reference
    assert len(run.frame_errors_ns) == len(split.stimulus) and min(run.frame_errors_ns) >= 0
    assert run.wall_s >= run.duration_s / 30.0 and run.scheduler in ("SCHED_FIFO 10", "SCHED_OTHER")


def _plant():
    return [e for e in load_vehicle("conv-100kw").build_ecus(truncate(load_cycle("udds"), 3.0)) if e.node != "HVSC"]


def test_the_plant_judges_the_replayed_dut_as_in_a_run(network, short_frames):
    split = split_trace(short_frames, network, "HVSC")
    judges = command_judges(_plant(), "HVSC", network)
    assert {j.node for j in judges} == {"ECM", "VDS"} and all(j.tx == {} for j in judges)
    run = replay(_hvsc(), network, split, judges=judges)
    assert run.outputs == split.reference  # judging sends nothing and changes nothing
    v = verdict(network, ["HVSC"], run.rx_reports, run.reactions)
    assert not v["failed"] and v["nodes"]["HVSC"]["frames_received"] > 0 and run.reactions == []


def test_a_dut_silent_on_a_command_trips_the_plant_in_a_replay(network, short_frames):
    """An HVSC that never sends HVSC_EngineCmd: the ECM's supervision reacts at its timeout (30 ms)."""
    hvsc = _hvsc()
    silent = SimpleNamespace(node="HVSC", period_s=hvsc.period_s, rx=hvsc.rx,
                             tx={k: v for k, v in hvsc.tx.items() if k != "HVSC_EngineCmd"}, step=hvsc.step)
    split = split_trace(short_frames, network, "HVSC")
    run = replay(silent, network, split, judges=command_judges(_plant(), "HVSC", network))
    [reaction] = run.reactions
    assert (reaction["node"], reaction["message"], reaction["cause"]) == ("ECM", "HVSC_EngineCmd", "silent")
    assert reaction["start_s"] == pytest.approx(0.032) and reaction["end_s"] is None  # 30 ms, at its 2 ms phase
    v = verdict(network, ["HVSC"], run.rx_reports, run.reactions)
    assert v["failed"] and v["failures"][0].startswith("HVSC: ECM engine to idle torque at 0.032 s")
