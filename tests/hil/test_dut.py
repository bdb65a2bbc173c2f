"""hil.dut: the verdict on the device under test from the plant's receivers and reactions."""

from types import SimpleNamespace

from hil.dut import DUT_FAILURE, above_trace_kph, default_dut, summary_lines, verdict
from hil.network import Network
from hil.paths import DBC_DEFAULT

NET = Network.from_file(DBC_DEFAULT)
CLEAN = {"frames": 100, "crc_errors": 0, "length_errors": 0, "stale_counter": 0, "out_of_range": 0, "undecoded": 0}


def reaction(start_s=8.0, last_valid_s=7.97, message="HVSC_MotorCmd", cause="silent"):
    return {"node": "MCU", "message": message, "reaction": "torque ramps to zero", "start_s": start_s,
            "last_valid_s": last_valid_s, "timeout_ms": 30.0, "cause": cause, "rejected": {}, "end_s": None}


def test_a_clean_dut_passes():
    reports = [{"HVSC_MotorCmd": {**CLEAN, "longest_silence_s": 0.01, "silence_from_s": 3.0}, "VDS_Status": CLEAN}]
    v = verdict(NET, ["HVSC"], reports, [])
    node = v["nodes"]["HVSC"]
    assert not v["failed"] and v["failures"] == []
    assert node["frames_received"] == 100  # VDS_Status is not the DUT's
    assert node["longest_silence"] == {"s": 0.01, "from_s": 3.0, "message": "HVSC_MotorCmd"}
    assert DUT_FAILURE not in (0, 1, 2)


def test_rejected_frames_and_reactions_fail_it_unless_a_fault_explains_them():
    reports = [{"HVSC_MotorCmd": {**CLEAN, "frames": 10, "crc_errors": 9}},
               {"HVSC_MotorCmd": {**CLEAN, "frames": 4, "crc_errors": 4}}]  # the receiver that saw most counts
    v = verdict(NET, ["HVSC"], reports, [reaction(cause="crc_errors")])
    assert v["failed"] and v["nodes"]["HVSC"]["rejected"] == {"crc_errors": 9}
    assert v["failures"][0] == "HVSC: 9 frame(s) rejected (crc_errors 9)"
    assert "MCU torque ramps to zero at 8.000 s" in v["failures"][1]
    fault = SimpleNamespace(kind="corrupt", target="HVSC_MotorCmd", start_s=7.9, end_s=20.0)
    v = verdict(NET, ["HVSC"], reports, [reaction(cause="crc_errors")], faults=[fault])
    assert not v["failed"] and v["nodes"]["HVSC"]["reactions"][0]["expected"]
    late = SimpleNamespace(kind="drop", target="HVSC_MotorCmd", start_s=1.0, end_s=2.0)
    assert verdict(NET, ["HVSC"], [], [reaction()], faults=[late])["failed"]  # 6 s after that fault's end


def test_a_machine_stall_over_the_silence_explains_a_reaction():
    v = verdict(NET, ["HVSC"], [], [reaction()], stalls_s=[(7.98, 8.02)])
    assert not v["failed"] and v["nodes"]["HVSC"]["reactions"][0]["stall"]
    assert verdict(NET, ["HVSC"], [], [reaction()], stalls_s=[(1.0, 1.05)])["failed"]


def test_a_late_activation_of_the_bench_s_own_sender_explains_a_reaction():
    """Our HVSC, on this bench, 40 ms late over the silence: the timing block's miss, not a DUT failure;
    another node's miss, or one long before, explains nothing."""
    v = verdict(NET, ["HVSC"], [], [reaction()], misses=[("HVSC", 7.975, 0.04)])
    assert not v["failed"] and v["nodes"]["HVSC"]["reactions"][0]["late_sender"]
    assert verdict(NET, ["HVSC"], [], [reaction()], misses=[("ECM", 7.975, 0.04)])["failed"]
    assert verdict(NET, ["HVSC"], [], [reaction()], misses=[("HVSC", 5.0, 0.04)])["failed"]


def test_foreign_senders_fail_it_and_the_dut_is_what_runs_outside():
    foreign = [{"message": "VDS_Status", "frames": 599, "first_s": 0.006},
               {"message": "BENCH_Control", "frames": 60, "first_s": 0.0}]
    v = verdict(NET, ["HVSC"], [], [], foreign=foreign)
    assert v["failed"] and v["failures"] == [
        "foreign sender: 659 frame(s) of 2 message(s) this bench sends came from another sender, from 0.000 s "
        "(BENCH_Control, VDS_Status): another bench, or a second copy of one of its nodes, is on the channel"]
    assert v["foreign_senders"] == [{**f, "expected": False} for f in foreign]
    assert default_dut(NET) == ["HVSC"] and default_dut(NET, ["MCU"]) == ["MCU"]
    assert summary_lines(v)[-1] == "foreign senders: 2"


def test_a_flood_of_an_unknown_id_fails_it_unless_an_injected_babble_explains_it():
    flood = {"message": None, "frame_id": "0x000", "frames": 900, "first_s": 5.0, "last_s": 6.99}
    v = verdict(NET, ["HVSC"], [], [], foreign=[flood])
    assert v["failed"] and v["failures"] == [
        "foreign sender: 900 frame(s) of 1 identifier(s) the DBC does not define came from another sender, "
        "from 5.000 s (id 0x000): a node babbles, or another network is on the channel"]
    babble = SimpleNamespace(kind="babble", target="HVSC", start_s=5.0, end_s=7.0, options={})
    v = verdict(NET, ["HVSC"], [], [], [babble], foreign=[flood])
    assert not v["failed"] and v["foreign_senders"][0]["expected"]
    other_id = SimpleNamespace(kind="babble", target="HVSC", start_s=5.0, end_s=7.0, options={"id": 0x10})
    assert verdict(NET, ["HVSC"], [], [], [other_id], foreign=[flood])["failed"]


def test_above_trace():
    assert above_trace_kph({"VDS.speed_m_per_s": [0.0, 11.0], "DRIVER.cycle_speed_m_per_s": [0.0, 10.0]}) == 3.6
    assert above_trace_kph({"t_s": [0.0]}) is None
