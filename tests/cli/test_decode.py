"""``hil decode``: values per message, --signals, --csv, standard input, counter/CRC faults."""

from __future__ import annotations

import csv
import io

from tests.hil.traces.conftest import record, write

import pytest


@pytest.fixture(scope="module")
def frames():
    return record(2.0)


def test_decodes_every_frame_with_units(hil, tmp_path, frames):
    path = write(tmp_path / "t.blf", frames)
    r = hil("decode", path)
    assert r.code == 0
    lines = r.out.splitlines()
    assert len(lines) == len(frames)
    first_pedals = next(line for line in lines if line.split()[1] == "080")  # DRIVER sends 8 ms into a tick
    assert first_pedals.split() == ["0.008000", "080", "DRIVER_Pedals(AccelPedalPos:", "0", "%,", "BrakePedalPos:",
                                    "20", "%,", "PedalValid:", "Valid)"]
    assert f"{len(frames)} frames; {len(frames)} decoded; 0 counter/CRC faults" in r.err


def test_value_table_names_unless_raw(hil, tmp_path, frames):
    path = write(tmp_path / "t.log", frames)
    named = hil("decode", path, "--signals", "HvscState,GearActual", "--csv", tmp_path / "n.csv")
    raw = hil("decode", path, "--signals", "HvscState,GearActual", "--raw")
    assert named.code == raw.code == 0
    assert "HvscState: Ready" in named.out and "GearActual: Gear1" in named.out
    assert "HvscState: 1" in raw.out and "HvscState: Ready" not in raw.out
    rows = list(csv.DictReader(open(tmp_path / "n.csv")))
    assert {r["value"] for r in rows if r["signal"] == "HvscState"} == {"Ready"}


def test_signals_matching_nothing_is_an_error(hil, tmp_path, frames):
    r = hil("decode", write(tmp_path / "t.log", frames), "--signals", "NoSuchSig")
    assert r.code == 2 and "--signals 'NoSuchSig': no signal of" in r.err and "Traceback" not in r.err


def test_signals_filter_and_csv(hil, tmp_path, frames):
    path = write(tmp_path / "t.log", frames)
    out = tmp_path / "values.csv"
    r = hil("decode", path, "--signals", "EngineTorqueReq,VDS_Status.Vehicle*", "--csv", out)
    assert r.code == 0
    assert {ln.split()[2].split("(")[0] for ln in r.out.splitlines()} == {"HVSC_EngineCmd", "VDS_Status"}
    rows = list(csv.DictReader(open(out)))
    assert {(row["message"], row["signal"]) for row in rows} == {("HVSC_EngineCmd", "EngineTorqueReq"),
                                                                ("VDS_Status", "VehicleSpeed")}
    assert rows[0]["unit"] in ("Nm", "km/h") and float(rows[0]["time_s"]) == 0.0


def test_reads_candump_from_standard_input(hil, tmp_path, frames, monkeypatch):
    path = write(tmp_path / "t.log", frames)
    monkeypatch.setattr("sys.stdin", io.StringIO(path.read_text()))
    r = hil("decode", "-", "--quiet")
    assert r.code == 0 and f"<stdin>" not in r.err and f"{len(frames)} decoded" in r.err


def test_reads_candump_default_format_without_timestamps(hil, monkeypatch):
    monkeypatch.setattr("sys.stdin", io.StringIO("  vcan0  080   [8]  00 00 D0 07 01 00 00 23\n"))
    r = hil("decode", "-")
    assert r.code == 0 and "DRIVER_Pedals(AccelPedalPos: 0 %, BrakePedalPos: 20 %" in r.out


def test_flags_crc_and_counter_faults(hil, tmp_path, frames):
    path = write(tmp_path / "t.log", frames)
    lines = path.read_text().splitlines(keepends=True)
    pedals = [i for i, ln in enumerate(lines) if " can0 080#" in ln]
    bad = lines[pedals[10]]
    lines[pedals[10]] = bad[:-3] + ("00" if bad[-3:-1] != "00" else "11") + "\n"  # CRC byte wrong
    del lines[pedals[20]]  # one frame lost: a counter gap
    path.write_text("".join(lines))
    r = hil("decode", path, "--signals", "AccelPedalPos")
    assert r.code == 0
    flagged = [ln for ln in r.out.splitlines() if "!" in ln]
    # a receiver drops the frame that fails its CRC, so the frame after it shows a gap too
    assert [ln.split("!")[1] for ln in flagged] == ["CRC", "GAP 1", "GAP 1"]
    assert "3 counter/CRC faults (DRIVER_Pedals crc ×1, DRIVER_Pedals gap ×2)" in r.err
