"""hil.supervision: a plant ECU acts on a command only while it is fresh and valid, else reacts."""

import math

import pytest

from ecus.supervision import Follow, RampTo, Reaction, torque_ramp
from hil.errors import DbcError
from hil.frame_check import OUT_OF_RANGE, FrameChecker
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.supervision import RESYNC_FRAMES, CommandSupervisor

NET = Network.from_file(DBC_DEFAULT)
MOTOR = NET.by_name["HVSC_MotorCmd"]
PEDALS = NET.by_name["DRIVER_Pedals"]
REACTIONS = {"HVSC_MotorCmd": torque_ramp("MotorTorqueReq", 250.0)}  # 2500 N·m/s


class Receiver:
    """One supervised receiver of HVSC_MotorCmd, stepped every 10 ms as a host does."""

    def __init__(self, reactions=REACTIONS, names=("HVSC_MotorCmd",)):
        self.checker = FrameChecker(NET, names, ranged=reactions)
        self.rx = {n: dict(NET.by_name[n].start_values) for n in names}
        self.sup = CommandSupervisor("MCU", NET, self.checker, reactions, self.rx)
        self.cmd = self.sup.command("HVSC_MotorCmd")
        self.counter = 0

    def frame(self, torque=100.0, counter=None, crc_ok=True, raw_torque=None):
        """Receive one frame as the host does: accepted values go to the command's latest."""
        data = MOTOR.codec.encode({"MotorTorqueReq": torque, "MotorEnable": 1},
                                  self.counter if counter is None else counter)
        if raw_torque is not None:  # past the encoder's saturation, CRC made valid again
            data = MOTOR.rewrite(data, {"MotorTorqueReq": raw_torque})
        if counter is None:
            self.counter = (self.counter + 1) % 16
        if not crc_ok:
            data = data[:7] + bytes([data[7] ^ 0xFF])
        verdict = self.cmd.receive(data, out := {})
        if verdict >= 0:
            self.cmd.latest.update(out)
        return verdict

    def step(self, t_s):
        self.sup.update(t_s)
        return self.rx["HVSC_MotorCmd"]["MotorTorqueReq"]


def test_fresh_commands_are_read_as_sent():
    r = Receiver()
    for k in range(10):
        r.frame(torque=10.0 * k)
        assert r.step(k * 0.01) == pytest.approx(10.0 * k)
    assert r.sup.episodes == []


def test_a_silent_command_trips_after_its_timeout_and_ramps_the_torque_to_zero():
    r = Receiver()
    r.frame(torque=100.0)
    assert r.step(0.0) == pytest.approx(100.0)
    assert MOTOR.timeout_ns == 30_000_000  # 3 cycle times of 10 ms
    assert r.step(0.01) == pytest.approx(100.0) and r.step(0.02) == pytest.approx(100.0)
    assert r.step(0.03) == pytest.approx(75.0)  # tripped at 30 ms: 2500 N·m/s × 10 ms off
    (episode,) = r.sup.episodes
    assert (episode.start_s, episode.last_valid_s, episode.cause, episode.end_s) == (0.03, 0.0, "silent", None)
    assert [r.step(t) for t in (0.04, 0.05, 0.06, 0.07)] == pytest.approx([50.0, 25.0, 0.0, 0.0])


def test_recovery_needs_frames_in_sequence():
    r = Receiver()
    r.step(0.0)
    for t in (0.01, 0.02, 0.03, 0.04):
        r.step(t)
    assert not r.cmd.valid
    r.counter = 9  # the DUT's counter moved on: the first frame back shows a gap
    r.frame(torque=40.0)
    assert r.step(0.05) == pytest.approx(0.0) and not r.cmd.valid
    r.frame(torque=40.0)
    assert RESYNC_FRAMES == 2 and r.step(0.06) == pytest.approx(40.0) and r.cmd.valid
    assert r.sup.episodes[0].end_s == 0.06


def test_a_frame_that_passes_a_broken_crc_by_chance_is_not_acted_on():
    r = Receiver()
    r.step(0.0)
    for k in range(1, 8):
        r.frame(torque=2000.0, crc_ok=False)
        r.step(k * 0.01)
    assert not r.cmd.valid and r.sup.episodes[0].cause == "crc_errors"
    assert r.sup.episodes[0].rejected == {"crc_errors": 3}  # those up to the trip
    r.frame(torque=2000.0, counter=(r.counter + 5) % 16)  # one lucky frame, its counter off
    r.frame(torque=2000.0, crc_ok=False)
    assert r.step(0.08) == 0.0


def test_values_out_of_their_dbc_range_are_rejected():
    r = Receiver()
    assert ("MotorTorqueReq", -3000, 3000) in MOTOR.ranged_signals()
    assert r.frame(raw_torque=32000) == OUT_OF_RANGE  # 3200 N·m fits the field (±3276.8), not the DBC's ±3000
    assert r.cmd.status["out_of_range"] == 1 and r.cmd.status["accepted"] == 0
    assert r.frame(torque=100.0, counter=0) == 0  # the counter was left alone: the next one is in sequence
    data = MOTOR.rewrite(MOTOR.codec.encode({"MotorTorqueReq": 0.0}, 0), {"MotorTorqueReq": 32000})
    plain = FrameChecker(NET, ["HVSC_MotorCmd"])  # a listener that does not ask for ranges reads it
    assert plain.by_name["HVSC_MotorCmd"].check(data, out := {}) == 0 and out["MotorTorqueReq"] == 3200.0


def test_follow_takes_another_signal_and_others_hold():
    reaction = Reaction("brakes follow the pedal", {"FrictionBrakeReq": Follow("DRIVER_Pedals", "BrakePedalPos", 100.0)})
    checker = FrameChecker(NET, ["HVSC_BrakeCmd", "DRIVER_Pedals"], ranged=["HVSC_BrakeCmd"])
    rx = {n: dict(NET.by_name[n].start_values) for n in ("HVSC_BrakeCmd", "DRIVER_Pedals")}
    rx["HVSC_BrakeCmd"]["BrakeLightReq"] = 1.0
    sup = CommandSupervisor("VDS", NET, checker, {"HVSC_BrakeCmd": reaction}, rx)
    sup.command("HVSC_BrakeCmd").latest.update(rx["HVSC_BrakeCmd"])
    rx["DRIVER_Pedals"]["BrakePedalPos"] = 30.0
    for t in (0.0, 0.01, 0.02, 0.03):
        sup.update(t)
    assert rx["HVSC_BrakeCmd"]["FrictionBrakeReq"] == 3000.0 and rx["HVSC_BrakeCmd"]["BrakeLightReq"] == 1.0


def test_a_ramp_at_once_and_a_reaction_on_a_signal_not_received_is_refused():
    assert RampTo(0.0, math.inf).describe("EngineTorqueReq", "Nm") == "EngineTorqueReq → 0 Nm at once"
    checker = FrameChecker(NET, ["HVSC_MotorCmd"])
    with pytest.raises(DbcError, match="uses a signal it does not receive"):
        CommandSupervisor("MCU", NET, checker, {"HVSC_MotorCmd": Reaction("x", {"Nope": RampTo(0, 1)})},
                          {"HVSC_MotorCmd": dict(MOTOR.start_values)})
    with pytest.raises(DbcError, match="which it does not receive"):
        CommandSupervisor("MCU", NET, checker, {"HVSC_GenCmd": Reaction("x", {})}, {})


def test_a_timeout_attribute_overrides_three_cycle_times(tmp_path):
    text = DBC_DEFAULT.read_text().replace(
        'BA_ "GenMsgCycleTime" BO_ 160 10;', 'BA_ "GenMsgCycleTime" BO_ 160 10;\nBA_ "GenSigTimeoutTime" SG_ 160 MotorTorqueReq 55;')
    path = tmp_path / "timeout.dbc"
    path.write_text(text)
    assert Network.from_file(path).by_name["HVSC_MotorCmd"].timeout_ns == 55_000_000
