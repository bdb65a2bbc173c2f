"""Command → reaction latency measured from bus traffic, as the DBC's HilReactionTo pairs declare."""

from __future__ import annotations

import can
import pytest

from hil.errors import DbcError
from hil.runtime.reaction_latency import WINDOW_S, ReactionMeter, reactions
from hil.network import Network

PAIR = "HVSC_EngineCmd.EngineTorqueReq -> ECM_Status.EngineTorque"


def frame(network, name, t_s, **values):
    m = network.message(name)
    return can.Message(arbitration_id=m.frame_id, data=m.codec.encode(values, 0), timestamp=t_s, is_extended_id=False)


def test_the_project_dbc_declares_the_plant_answers(network):
    pairs = {(r.command_message, r.reaction_message) for r in reactions(network)}
    assert pairs == {("HVSC_EngineCmd", "ECM_Status"), ("HVSC_MotorCmd", "MCU_Status"),
                     ("HVSC_GenCmd", "GCU_Status"), ("HVSC_BrakeCmd", "VDS_Status")}


def test_latency_is_command_frame_to_the_first_frame_with_its_value(network):
    meter = ReactionMeter(network)
    meter(frame(network, "ECM_Status", 0.000, EngineTorque=0.0))
    meter(frame(network, "HVSC_EngineCmd", 0.001, EngineTorqueReq=50.0))
    meter(frame(network, "ECM_Status", 0.010, EngineTorque=0.0))    # not yet acted on
    meter(frame(network, "ECM_Status", 0.0125, EngineTorque=50.0))  # the answer: 11.5 ms
    meter(frame(network, "HVSC_EngineCmd", 0.021, EngineTorqueReq=80.0))
    meter(frame(network, "ECM_Status", 0.0215, EngineTorque=80.0))  # 0.5 ms
    report = meter.report()
    assert set(report) == {PAIR}  # pairs whose command never appeared are not reported
    entry = report[PAIR]
    assert entry["events"] == 2 and entry["unanswered"] == 0 and entry["overtaken"] == 0
    assert entry["max_ms"] == pytest.approx(11.5) and entry["p50_ms"] == pytest.approx(6.0)


def test_clamped_and_overtaken_commands_are_counted_not_timed(network):
    meter = ReactionMeter(network)
    meter(frame(network, "HVSC_EngineCmd", 0.00, EngineTorqueReq=500.0))  # above WOT: the engine gives 250
    meter(frame(network, "ECM_Status", 0.01, EngineTorque=250.0))
    meter(frame(network, "HVSC_EngineCmd", 1.00, EngineTorqueReq=10.0))
    meter(frame(network, "HVSC_EngineCmd", 1.01, EngineTorqueReq=20.0))
    meter(frame(network, "ECM_Status", 1.02, EngineTorque=20.0))  # 10 Nm was never shown: overtaken
    entry = meter.report()[PAIR]
    assert entry["unanswered"] == 1 and entry["overtaken"] == 1 and entry["events"] == 1
    assert entry["max_ms"] == pytest.approx(10.0)
    assert 1.0 > WINDOW_S  # the 500 Nm request expired before the next command


def test_frames_with_a_bad_crc_are_ignored(network):
    meter = ReactionMeter(network)
    meter(frame(network, "HVSC_EngineCmd", 0.0, EngineTorqueReq=50.0))
    bad = frame(network, "ECM_Status", 0.005, EngineTorque=50.0)
    bad.data[7] ^= 0xFF
    meter(bad)
    meter(frame(network, "ECM_Status", 0.010, EngineTorque=50.0))
    assert meter.report()[PAIR]["max_ms"] == pytest.approx(10.0)


def test_a_reaction_naming_a_missing_signal_is_a_clear_error(dbc_path, tmp_path):
    text = dbc_path.read_text().replace('"HVSC_EngineCmd.EngineTorqueReq"', '"HVSC_EngineCmd.NoSuchSignal"')
    bad = tmp_path / "bad.dbc"
    bad.write_text(text)
    with pytest.raises(DbcError, match="ECM_Status.EngineTorque has HilReactionTo 'HVSC_EngineCmd.NoSuchSignal'"):
        reactions(Network.from_file(bad))


@pytest.mark.parametrize("vehicle", ["conv-100kw", "series-base"])
def test_in_lockstep_each_latency_is_the_designed_phase_offset(network, vehicle):
    from hil.cycles import load_cycle, truncate
    from hil.runtime.runner import run_lockstep
    from hil.vehicles import load_vehicle

    meter = ReactionMeter(network)
    run_lockstep(load_vehicle(vehicle), truncate(load_cycle("udds"), 60.0), network, listeners=[meter],
                 metrics=False)
    report = meter.report()
    hvsc = network.phases["HVSC"]
    timed = {pair: entry for pair, entry in report.items() if entry["events"]}  # a series' ECM is not run
    assert len(timed) >= 2, report
    for pair, entry in timed.items():
        reactor = network.phases[network.message(pair.split("-> ")[1].split(".")[0]).senders[0]]
        designed_ms = (reactor - hvsc) / 1e6  # 2 ms from the HVSC to an actuator, 6 ms to VDS
        assert entry["p50_ms"] == entry["max_ms"] == pytest.approx(designed_ms, abs=1e-6), (pair, entry)
