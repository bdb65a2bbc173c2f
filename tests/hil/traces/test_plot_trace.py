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


def test_panels_spec():
    from hil.traces.plot import panels
    assert panels("A+B, C") == [["A", "B"], ["C"]] and panels(",") == []


def test_overlay_and_value_names(hil, tmp_path, short_frames, monkeypatch):
    import matplotlib.figure
    figures = []
    original = matplotlib.figure.Figure.savefig
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig",
                        lambda self, *a, **k: figures.append(self) or original(self, *a, **k))
    trace = write(tmp_path / "t.log", short_frames)
    r = hil("plot", trace, "--signals", "TargetSpeed+VehicleSpeed,GearActual", "--out", tmp_path / "o.png")
    assert r.code == 0, r.err
    (fig,) = figures
    speed, gear = [ax for ax in fig.axes]
    assert [line.get_label() for line in speed.get_lines()] == ["DRIVER_Status.TargetSpeed", "VDS_Status.VehicleSpeed"]
    assert speed.get_legend() is not None
    labels = [t.get_text() for t in gear.get_yticklabels()]
    assert "Neutral" in labels and "Gear1" in labels
