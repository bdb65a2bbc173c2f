"""hil.node_leave: an outside ECU's NODE_Leave frame, read back by the bench and shown in the verdict."""

import can

from hil.dut import summary_lines, verdict
from hil.node_leave import SIGINT, SIGTERM, LeaveWatch, leave_frame


def test_a_leave_frame_reads_back_with_its_node_reason_and_time(network):
    watch = LeaveWatch(network)
    watch(leave_frame(network, "HVSC", SIGTERM, 10.234))
    watch(leave_frame(network, "ECM", SIGINT, 3.0))
    watch(can.Message(arbitration_id=network.message("HVSC_Status").frame_id, data=bytes(8)))  # not one
    assert watch.left == {"HVSC": {"t_s": 10.23, "reason": "SIGTERM"}, "ECM": {"t_s": 3.0, "reason": "SIGINT"}}
    frame = leave_frame(network, "HVSC", SIGTERM, 1.0)
    frame.data[7] ^= 0xFF  # a broken CRC: not taken
    fresh = LeaveWatch(network)
    fresh(frame)
    assert fresh.left == {}


def test_the_verdict_shows_that_the_node_left(network):
    v = verdict(network, ["HVSC"], [], [], left={"HVSC": {"t_s": 10.23, "reason": "SIGTERM"}})
    assert v["nodes"]["HVSC"]["left"] == {"t_s": 10.23, "reason": "SIGTERM"} and not v["failed"]
    assert summary_lines(v)[0].endswith("; left at 10.230 s (SIGTERM)")
    assert verdict(network, ["HVSC"], [], [])["nodes"]["HVSC"]["left"] is None


def test_a_network_without_the_message_sends_and_reads_nothing(dbc_path, tmp_path):
    from hil.network import Network
    renamed = tmp_path / "other.dbc"
    renamed.write_text(dbc_path.read_text().replace("NODE_Leave", "OTHER_Leave"))
    other = Network.from_file(renamed)
    assert leave_frame(other, "HVSC", SIGTERM, 1.0) is None
    watch = LeaveWatch(other)
    watch(can.Message(arbitration_id=1776, data=bytes(8)))
    assert watch.left == {}
