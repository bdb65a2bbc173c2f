"""Traces whose frames step back a few µs (several senders on one bus, ``candump -L``): read in
time order with a counted warning; a larger step back is still corruption; our writers stamp monotone."""

from __future__ import annotations

import can
import pytest

from hil.traces import open_reader
from tests.hil.traces.conftest import write, write_as_stamped

JITTER_S = 4e-6


def _jittered(frames):
    """Every other frame stamped 4 µs late: where two frames share a tick, time steps back."""
    return [can.Message(timestamp=m.timestamp + (JITTER_S if k % 2 == 0 else 0.0),
                        arbitration_id=m.arbitration_id, is_extended_id=m.is_extended_id, data=m.data, check=False)
            for k, m in enumerate(frames)]


def _python_can_log(path, frames):
    """Written by python-can's own writer, not ours (ours would stamp them monotone)."""
    with can.Logger(str(path)) as w:
        for m in frames:
            w(m)
    return path


@pytest.fixture
def candump_log(tmp_path, short_frames):
    """As ``candump -L`` writes it: each frame as stamped, in arrival order."""
    return write_as_stamped(tmp_path / "rt.log", _jittered(short_frames))


def test_the_reader_orders_and_counts_small_backsteps(candump_log, short_frames):
    reader = open_reader(candump_log)
    got = list(reader)
    times = [m.timestamp for m in got]
    assert len(got) == len(short_frames)
    assert times == sorted(times)
    assert reader.backsteps > 0 and reader.max_backstep_s == pytest.approx(JITTER_S, rel=1e-3)
    assert "put back in time order" in reader.backstep_warning()


@pytest.mark.parametrize("suffix", [".blf", ".asc"])
def test_decode_plot_replay_read_backsteps(hil, tmp_path, short_frames, candump_log, suffix):
    other = _python_can_log(tmp_path / f"rt{suffix}", _jittered(short_frames))
    for path in (candump_log, other):
        r = hil("decode", path, "--quiet")
        assert r.code == 0 and "put back in time order" in r.err and "Traceback" not in r.err, r.err
        r = hil("plot", path, "--signals", "VehicleSpeed", "--out", tmp_path / "p.png")
        assert r.code == 0, r.err
        r = hil("replay", path)
        assert "time goes backwards" not in r.err and "Traceback" not in r.err, r.err


def test_our_writer_stamps_monotone(tmp_path, short_frames):
    path = write(tmp_path / "w.log", _jittered(short_frames))
    reader = open_reader(path)
    times = [m.timestamp for m in reader]
    assert times == sorted(times) and reader.backsteps == 0
    assert len(times) == len(short_frames)
