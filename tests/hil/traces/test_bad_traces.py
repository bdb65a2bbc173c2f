"""Bad traces: one clear ``hil: error`` line and exit 2, never a traceback (unknown ids: a counted warning)."""

from __future__ import annotations

import os

import can
import pytest

from hil.traces import TraceError, open_reader
from tests.hil.traces.conftest import write, write_as_stamped

EXIT = 2


def _decode(hil, path):
    r = hil("decode", path, "--quiet")
    assert "Traceback" not in r.err
    return r


@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf", ".trc", ".csv"])
def test_truncated(hil, tmp_path, short_frames, suffix):
    path = write(tmp_path / f"t{suffix}", short_frames)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) * 2 // 3 + 5])  # cut inside a frame
    r = _decode(hil, path)
    assert r.code == EXIT and "truncated" in r.err and r.err.count("\n") == 1, r.err


def test_truncated_mf4(hil, tmp_path, short_frames):
    pytest.importorskip("asammdf")
    path = write(tmp_path / "t.mf4", short_frames)
    path.write_bytes(path.read_bytes()[:3000])
    r = _decode(hil, path)
    assert r.code == EXIT and r.err.startswith(f"hil: error: {path}: ") and r.err.count("\n") == 1, r.err


@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf", ".trc", ".mf4", ".csv"])
def test_garbage_bytes(hil, tmp_path, suffix):
    path = tmp_path / f"garbage{suffix}"
    path.write_bytes(os.urandom(5000))
    r = _decode(hil, path)
    assert r.code == EXIT and "not a" in r.err and r.err.count("\n") == 1, r.err


def test_garbage_line_inside_a_candump_log(hil, tmp_path, short_frames):
    path = write(tmp_path / "g.log", short_frames)
    lines = path.read_text().splitlines(keepends=True)
    lines[100] = "(0.3) can0 this is not a frame\n"
    path.write_text("".join(lines))
    r = _decode(hil, path)
    assert r.code == EXIT and "line 101: not a candump frame" in r.err


def test_wrong_extension_names_the_real_format(hil, tmp_path, short_frames):
    blf = write(tmp_path / "x.blf", short_frames)
    renamed = blf.rename(tmp_path / "x.asc")
    r = _decode(hil, renamed)
    assert r.code == EXIT and "the content is BLF (Vector binary), not ASC (Vector ASCII): rename it to x.blf" in r.err


def test_unsupported_extension(hil, tmp_path):
    path = tmp_path / "x.txt"
    path.write_text("hello\n")
    r = _decode(hil, path)
    assert r.code == EXIT and "unsupported trace format" in r.err and ".blf" in r.err


def test_missing_and_empty_files(hil, tmp_path):
    assert "trace file not found" in _decode(hil, tmp_path / "none.blf").err
    (tmp_path / "empty.log").write_text("")
    assert "empty file" in _decode(hil, tmp_path / "empty.log").err


def test_ids_not_in_the_dbc_are_a_counted_warning(hil, tmp_path, short_frames):
    extra = [can.Message(timestamp=m.timestamp, arbitration_id=0x7F0 + (k % 2), data=b"\x01\x02", check=False)
             for k, m in enumerate(short_frames[:30])]
    frames = sorted([*short_frames, *extra], key=lambda m: m.timestamp)
    path = write(tmp_path / "u.blf", frames)
    r = _decode(hil, path)
    assert r.code == 0
    assert "hil: warning: 30 frames with ids not in the DBC, not decoded (0x7F0 ×15, 0x7F1 ×15)" in r.err


@pytest.mark.parametrize("suffix", [".log", ".blf", ".csv"])
def test_time_going_backwards(hil, tmp_path, short_frames, suffix):
    frames = list(short_frames)
    late = frames[500]
    frames[500] = can.Message(timestamp=late.timestamp - 0.5, arbitration_id=late.arbitration_id,
                              data=late.data, check=False)
    path = write_as_stamped(tmp_path / f"b{suffix}", frames)
    r = _decode(hil, path)
    assert r.code == EXIT and "frame 501: time goes backwards" in r.err, r.err


def test_the_reader_raises_trace_error(tmp_path):
    path = tmp_path / "g.blf"
    path.write_bytes(b"LOGG" + os.urandom(300))
    with pytest.raises(TraceError):
        list(open_reader(path))
