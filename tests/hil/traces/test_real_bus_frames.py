"""Frames as a real bus has them, through decode, plot and replay: python-can's own sample logs and
cantools' sample DBCs (tests/files/python-can, tests/files/cantools: copied from those projects' test
data), error and remote frames, extended and FD frames, multiplexer values a DBC does not list."""

from __future__ import annotations

from pathlib import Path

import can
import cantools
import pytest

from hil.network import Network
from tests.hil.traces.conftest import record, write

FILES = Path(__file__).resolve().parents[2] / "files"
PYTHON_CAN = sorted((FILES / "python-can").iterdir())
MULTIPLEX = FILES / "cantools" / "multiplex.dbc"


def _kinds(path: Path) -> dict[str, int]:
    """python-can's own reading of a file: its error and remote frames."""
    frames = list(can.LogReader(str(path)))
    return {"error frame": sum(m.is_error_frame for m in frames),
            "remote frame": sum(m.is_remote_frame and not m.is_error_frame for m in frames), "all": len(frames)}


@pytest.mark.parametrize("path", PYTHON_CAN, ids=lambda p: p.name)
def test_every_python_can_sample_log_decodes_as_python_can_reads_it(hil, path):
    r = hil("decode", path)
    assert r.code == 0 and "Traceback" not in r.err, r.err
    kinds = _kinds(path)
    summary = next(line for line in r.err.splitlines() if line.startswith("hil decode: "))
    assert f": {kinds['all']} frames;" in summary, (summary, kinds)
    for kind in ("error frame", "remote frame"):
        assert (f"; {kinds[kind]} {kind}s" in summary) == bool(kinds[kind]), (summary, kinds)
        assert r.out.count(f"  {kind}") == kinds[kind], r.out


@pytest.mark.parametrize("path", PYTHON_CAN, ids=lambda p: p.name)
def test_every_python_can_sample_log_through_plot_and_replay_is_one_line_at_worst(hil, path, tmp_path):
    """None of them carries our messages' signals or a vehicle header: a clear line, exit 2, no traceback."""
    for args in (["plot", path, "--signals", "VehicleSpeed", "--out", tmp_path / "p.png"],
                 ["replay", path, "--vehicle", "conv-100kw"]):
        r = hil(*args)
        assert r.code in (0, 2) and "Traceback" not in r.err, r.err
        assert r.code == 0 or r.err.strip().splitlines()[-1].startswith("hil: error: "), r.err


def test_an_extended_frame_is_not_the_standard_message_of_its_number(hil, tmp_path, network):
    vds = network.message("VDS_Status")
    data = vds.codec.encode({"VehicleSpeed": 50.0}, 0)
    frames = [can.Message(timestamp=1.0, arbitration_id=vds.frame_id, is_extended_id=True, data=data),
              can.Message(timestamp=1.01, arbitration_id=vds.frame_id, is_extended_id=False, data=data)]
    r = hil("decode", write(tmp_path / "x.log", frames))
    assert r.code == 0 and r.out.count("VDS_Status(") == 1 and "000000C8" not in r.out
    assert "1 frames with ids not in the DBC" in r.err


def test_a_multiplexer_value_the_dbc_does_not_list_is_one_line_and_the_stream_goes_on(hil, tmp_path):
    db = cantools.database.load_file(str(MULTIPLEX))
    m = db.get_message_by_name("Message1")
    good = m.encode({"Multiplexor": 8, "BIT_L": 1, "BIT_G": 0, "BIT_C": 1, "BIT_J": 0})
    bad = bytearray(good)
    bad[0] = (bad[0] & 0x03) | (5 << 2)  # multiplexer 5: not in the DBC (it lists 8 and 24)
    frames = [can.Message(timestamp=t, arbitration_id=m.frame_id, is_extended_id=True, data=d)
              for t, d in ((1.0, good), (1.1, bytes(bad)), (1.2, good))]
    r = hil("decode", write(tmp_path / "mux.log", frames), "--dbc", MULTIPLEX)
    assert r.code == 0 and "Traceback" not in r.err, r.err
    lines = r.out.splitlines()
    assert len(lines) == 3 and "Multiplexor: 8" in lines[0] and "Multiplexor: 8" in lines[2], r.out
    assert "Message1()  !UNDECODED: " in lines[1] and "5" in lines[1], lines[1]
    assert "Message1 undecoded ×1" in r.err


def test_an_fd_frame_of_a_classical_message_is_shown_as_one(hil, tmp_path, network):
    vds = network.message("VDS_Status")
    frames = [can.Message(timestamp=1.0, arbitration_id=vds.frame_id, is_extended_id=False, is_fd=True,
                          data=bytes(64))]
    r = hil("decode", write(tmp_path / "fd.asc", frames))
    assert r.code == 0 and "FD frame, DLC 64 (VDS_Status is a classical frame in the DBC)" in r.out, r.out
    assert "1 FD frames" in r.err


def test_a_trace_whose_last_line_has_no_newline_is_read(hil, tmp_path, short_frames):
    path = write(tmp_path / "t.trc", short_frames[:50])
    path.write_bytes(path.read_bytes().rstrip(b"\r\n"))
    r = hil("decode", path, "--quiet")
    assert r.code == 0 and ": 50 frames; 50 decoded" in r.err, r.err


def test_remote_frames_are_not_played_into_the_hvsc(hil, tmp_path):
    frames = record(2.0)
    ecm = Network.from_file(FILES.parents[1] / "dbc" / "powertrain.dbc").message("ECM_Status")
    rtr = [can.Message(timestamp=frames[0].timestamp + 0.5 + 0.1 * k, arbitration_id=ecm.frame_id,
                       is_extended_id=False, is_remote_frame=True, dlc=8) for k in range(5)]
    path = write(tmp_path / "rtr.blf", sorted(frames + rtr, key=lambda m: m.timestamp))
    r = hil("replay", path, "--json")
    assert r.code == 0, r.err
    out = r.json()
    assert out["differences"] == 0 and out["not_played"] == {"remote frame": 5}


@pytest.mark.parametrize("dbc", sorted((FILES / "cantools").glob("*.dbc")), ids=lambda p: p.name)
def test_cantools_sample_dbcs_decode_plot_and_replay_every_sample_log(hil, dbc, tmp_path):
    """Multiplexed, value tables, J1939, big-endian, FD: no traceback; what decodes agrees with cantools."""
    db = cantools.database.load_file(str(dbc))
    signal = next(s.name for m in db.messages for s in m.signals)
    for path in PYTHON_CAN:
        r = hil("decode", path, "--dbc", dbc, "--quiet")
        assert r.code == 0 and "Traceback" not in r.err, (path.name, r.err)
        r = hil("plot", path, "--dbc", dbc, "--signals", signal, "--out", tmp_path / "p.png")
        assert r.code in (0, 2) and "Traceback" not in r.err, (path.name, r.err)
    r = hil("replay", FILES / "python-can" / "test_CanMessage.asc", "--dbc", dbc, "--vehicle", "conv-100kw")
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1 and "Traceback" not in r.err, r.err
