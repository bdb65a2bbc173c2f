"""``hil.monitor.MonitorModel``: every message of a lockstep recording, its values by name, its period
against the DBC cycle time, and the counter/CRC faults and silences injected into it."""

from __future__ import annotations

import copy
from pathlib import Path

import can
import pytest

from hil.cycles import load_cycle, truncate
from hil.diag import vehicle_inputs
from hil.monitor import MonitorModel
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.vehicles import load_vehicle
from tests.hil.traces.conftest import record

WIDTH, HEIGHT = 120, 1000
MULTIPLEX = Path(__file__).resolve().parents[1] / "files" / "cantools" / "multiplex.dbc"


@pytest.fixture(scope="module")
def frames():
    return record(3.0)


@pytest.fixture(scope="module")
def network():
    return Network.from_file(DBC_DEFAULT)


def _fed(network, frames, **kw) -> MonitorModel:
    model = MonitorModel(network, **kw)
    for msg in frames:
        model.update(msg)
    return model


def test_every_message_with_value_names_and_its_dbc_period(network, frames):
    model = _fed(network, frames)
    screen = "\n".join(model.render(WIDTH, HEIGHT))
    names = {network.by_id[m.arbitration_id].name for m in frames}
    assert len(names) >= 10 and all(n in screen for n in names)
    assert "HvscState: Ready" in screen and "GearActual: Gear1" in screen and "RunState: Run" in screen
    assert "EngineSpeed: 800 rpm" in screen
    assert screen.splitlines()[1].startswith("HVSC Ready   DiagCode 0x0000 none")
    assert f"{len(frames)} frames" in screen and "E2E ok" in screen and model.alerts == set()
    for state in model.messages.values():
        assert state.period_ms == pytest.approx(state.cycle_ms, rel=0.01), state.message.name
        assert state.jitter_ms < 0.01 * state.cycle_ms            # lockstep: on the tick
        assert state.health(model.now_s) == "ok"


def test_raw_shows_numbers(network, frames):
    screen = "\n".join(_fed(network, frames, raw=True).render(WIDTH, HEIGHT))
    assert "HvscState: 1" in screen and "HvscState: Ready" not in screen
    assert "HVSC 1" in screen


def _corrupt(msg):
    bad = copy.copy(msg)
    data = bytearray(msg.data)
    data[0] ^= 0x01                       # a payload bit flipped, the CRC left as it was
    bad.data = data
    return bad


def test_a_corrupted_crc_and_a_counter_gap_are_flagged(network, frames):
    ecm = network.message("ECM_Status").frame_id
    ecm_idx = [i for i, m in enumerate(frames) if m.arbitration_id == ecm]
    corrupt_at, drop_at = ecm_idx[100], ecm_idx[280]
    played = [(_corrupt(m) if i == corrupt_at else m) for i, m in enumerate(frames) if i != drop_at]
    model = _fed(network, played)
    state = model.row("ECM_Status")
    # the corrupted frame is a CRC error; its counter is not trusted, so the next one is a gap of 1
    # (as a receiver sees it); the dropped frame is another gap of 1
    assert dict(state.faults) == {"crc": 1, "gap": 2}
    assert all(not s.faults for (fid, _, _), s in model.messages.items() if fid != ecm)
    lines = model.render(WIDTH, HEIGHT)
    [row] = [i for i, line in enumerate(lines) if "ECM_Status" in line]
    assert "crc 1 gap 2 (last gap 1" in lines[row] and model.alerts == {row}
    assert "E2E faults 3" in lines[0]
    assert state.jitter_ms == pytest.approx(10.0, abs=0.1)   # the lost frame: one 20 ms interval among the last 50


def test_a_message_that_stops_is_silent(network, frames):
    ecm = network.message("ECM_Limits").frame_id
    model = _fed(network, [m for m in frames if m.arbitration_id != ecm or m.timestamp < 1.0])
    [line] = [line for line in model.render(WIDTH, HEIGHT) if "ECM_Limits" in line]
    assert line.endswith("ok  SILENT")


def test_the_screen_fits_the_window_and_scrolls(network, frames):
    model = _fed(network, frames)
    lines = model.render(60, 12)
    assert len(lines) == 12 and all(len(line) <= 60 for line in lines)
    assert lines[-1].startswith("... ") and "more lines" in lines[-1]
    assert model.render(60, 12, scroll=1000)[3] != lines[3] and model.scroll > 0
    assert model.render(0, 0) == [] and len(model.render(80, 1)) == 1


def test_the_diag_code_by_name_of_the_vehicle_s_hvsc(network, frames):
    inputs = vehicle_inputs(load_vehicle("conv-100kw"), truncate(load_cycle("udds"), 1.0))
    status = network.message("HVSC_Status")
    msg = copy.copy(next(m for m in frames if m.arbitration_id == status.frame_id))
    msg.data = bytearray(status.codec.encode({"HvscState": 3, "DiagCode": 0x1003}, 0))
    named = MonitorModel(network, inputs)
    named.update(msg)
    assert named.hvsc_line() == "HVSC SafeState   DiagCode 0x1003 timeout ECM_Status"
    assert "DiagCode: 0x1003 timeout ECM_Status" in "\n".join(named.render(WIDTH, HEIGHT))
    guessed = MonitorModel(network)
    guessed.update(msg)
    assert guessed.hvsc_line().startswith("HVSC SafeState   DiagCode 0x1003 timeout BMS_Status (input named")
    assert MonitorModel(network).hvsc_line() == "HVSC  (no HVSC_Status yet)"


def test_a_real_timeout_named_as_the_hvsc_means_it(network):
    """drop:ECM_Status on conv-100kw: the monitor calls the HVSC's DiagCode ``timeout ECM_Status``."""
    from hil.faults import parse_fault
    from hil.runtime.runner import run_lockstep

    vehicle, cycle = load_vehicle("conv-100kw"), truncate(load_cycle("udds"), 2.0)
    frames: list = []
    run_lockstep(vehicle, cycle, network, faults=[parse_fault("drop:ECM_Status@1s+0.5s", network)],
                 listeners=[frames.append], metrics=False)
    model = MonitorModel(network, vehicle_inputs(vehicle, cycle))
    status = network.message("HVSC_Status").frame_id
    for msg in frames:
        model.update(msg)
        if msg.arbitration_id == status and model.row("HVSC_Status").values["DiagCode"]:
            break
    assert model.hvsc_line().startswith("HVSC SafeState   DiagCode 0x1003 timeout ECM_Status")
    [row] = [line for line in model.render(WIDTH, HEIGHT) if line.startswith("0B0  ECM_Status")]
    assert row.endswith("ok  SILENT")


def _mux_frames():
    """Message1 of cantools' multiplex.dbc: multiplexer 8, then 24, then 5 (a value the DBC does not list)."""
    import cantools
    db = cantools.database.load_file(str(MULTIPLEX))
    m = db.get_message_by_name("Message1")
    bits = {"BIT_L": 1, "BIT_G": 0, "BIT_C": 1, "BIT_J": 0, "BIT_K": 1, "BIT_D": 0, "BIT_B": 1, "BIT_F": 0,
            "BIT_H": 1, "BIT_E": 0, "BIT_A": 1}
    eight, twenty_four = (m.encode({"Multiplexor": mux, **bits}, strict=False) for mux in (8, 24))
    five = bytes([(eight[0] & 0x03) | (5 << 2)]) + eight[1:]
    payloads = [eight, twenty_four, five] * 20
    return [can.Message(timestamp=0.1 * k, arbitration_id=m.frame_id, is_extended_id=True, data=d)
            for k, d in enumerate(payloads)]


def test_a_multiplexed_message_has_a_row_per_multiplexer_value():
    network = Network.from_file(MULTIPLEX)
    model = MonitorModel(network)
    for msg in _mux_frames():
        model.update(msg)
    assert model.row("Message1", Multiplexor=8).values["BIT_L"] == 1
    assert model.row("Message1", Multiplexor=24).values["BIT_A"] == 1
    assert model.row("Message1").faults == {"undecoded": 20}  # the unlisted value: the message's own row
    text = "\n".join(model.render(WIDTH, HEIGHT))
    assert "00123456  Message1 [Multiplexor=8]" in text and "00123456  Message1 [Multiplexor=24]" in text
    assert "undecoded 20" in text


def test_filter_single_line_reset_and_the_bus_load(network, frames):
    model = MonitorModel(network, only="HVSC_*,ECM_Status", single_line=True, bitrate_bps=250_000)
    for msg in frames:
        model.update(msg)
    table, _ = model.table_lines(400)
    names = {line.split()[1] for line in table[1:]}
    assert names == {"HVSC_EngineCmd", "HVSC_BrakeCmd", "HVSC_Status", "ECM_Status"}
    assert all("HvscState: " not in line for line in table if "HVSC_Status" not in line)
    assert any("HVSC_Status" in line and "HvscState: " in line for line in table)  # on the row's own line
    # conv-100kw: 7 eight-byte frames per 10 ms and 5 per 100 ms, each 135 bits at worst (hil.buses.wire_timing)
    assert model.bus_load_pct == pytest.approx((700 + 50) * 135 / 250_000 * 100, rel=0.03)
    assert "load " in model.summary_line()
    model.reset()
    assert model.frames == 0 and model.messages == {} and model.bus_load_pct is None


def test_error_and_remote_frames_are_counted_in_the_header(network):
    model = MonitorModel(network)
    vds = network.message("VDS_Status")
    model.update(can.Message(timestamp=0.0, is_error_frame=True))
    model.update(can.Message(timestamp=0.1, arbitration_id=vds.frame_id, is_extended_id=False,
                             is_remote_frame=True, dlc=8))
    model.update(can.Message(timestamp=0.2, arbitration_id=vds.frame_id, is_extended_id=False, is_fd=True,
                             data=bytes(64)))
    assert model.messages == {}  # none of them is a frame of VDS_Status
    assert "1 FD frames, 1 error frames, 1 remote frames" in model.summary_line()
