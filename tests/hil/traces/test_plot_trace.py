"""``hil plot TRACE --signals A,B --out F.png``: signals of a recorded trace over time."""

from __future__ import annotations

import pytest

from tests.hil.traces.conftest import write

pytest.importorskip("matplotlib")


def test_plots_signals_of_a_trace(hil, tmp_path, short_frames):
    trace = write(tmp_path / "t.trc", short_frames)
    out = tmp_path / "signals.png"
    r = hil("plot", trace, "--signals", "AccelPedalPos,HVSC_EngineCmd.EngineTorqueReq", "--out", out)
    assert r.code == 0, r.err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "2 signals" in r.out


@pytest.mark.parametrize("signals, message", [("NoSuchSignal", "no such signal"),
                                              ("HVSC_EngineCmd.AccelPedalPos", "no such signal"),
                                              (",", "expected one or more signal names")])
def test_bad_signal_names(hil, tmp_path, short_frames, signals, message):
    trace = write(tmp_path / "t.log", short_frames)
    r = hil("plot", trace, "--signals", signals, "--out", tmp_path / "x.png")
    assert r.code == 2 and message in r.err


def test_needs_cycle_or_signals(hil, tmp_path):
    r = hil("plot", "conv-100kw", "--out", tmp_path / "x.png")
    assert r.code == 2 and "--cycle" in r.err and "--signals" in r.err
