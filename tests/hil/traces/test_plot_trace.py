"""``hil plot TRACE --signals A,B --out F.png``: signals of a recorded trace over time."""

from __future__ import annotations

import can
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


def test_overlay_and_value_names(hil, tmp_path, short_frames, saved_figures):
    trace = write(tmp_path / "t.log", short_frames)
    r = hil("plot", trace, "--signals", "TargetSpeed+VehicleSpeed,GearActual", "--out", tmp_path / "o.png")
    assert r.code == 0, r.err
    (fig,) = saved_figures
    speed, gear = [ax for ax in fig.axes]
    assert [line.get_label() for line in speed.get_lines()] == ["DRIVER_Status.TargetSpeed", "VDS_Status.VehicleSpeed"]
    assert speed.get_legend() is not None
    labels = [t.get_text() for t in gear.get_yticklabels()]
    assert "Neutral" in labels and "Gear1" in labels


#: a real-time recording's first frame, in epoch seconds (2026-12-24 04:31:53.203 UTC)
EPOCH_S = 1_798_086_713.203249


def _shifted(frames, by_s: float):
    return [can.Message(timestamp=m.timestamp + by_s, arbitration_id=m.arbitration_id, data=m.data,
                        is_extended_id=m.is_extended_id) for m in frames]


def test_time_is_from_the_trace_start(hil, tmp_path, short_frames, saved_figures):
    """A real-time trace is stamped in epoch seconds: the x axis starts at its first frame, not at 1970."""
    signals = "EngineTorqueReq,VehicleSpeed"
    for name, frames in (("virtual.log", short_frames), ("epoch.log", _shifted(short_frames, EPOCH_S))):
        r = hil("plot", write(tmp_path / name, frames), "--signals", signals, "--out", tmp_path / f"{name}.png")
        assert r.code == 0, r.err
    virtual, epoch = ([line.get_xdata() for ax in fig.axes for line in ax.get_lines()] for fig in saved_figures)
    assert epoch[0][0] == 0.0  # HVSC_EngineCmd: the trace's first frame
    assert 0 < epoch[1][0] < 0.01 and max(x[-1] for x in epoch) == pytest.approx(3.0, abs=1e-5)
    for a, b in zip(virtual, epoch):
        assert a == pytest.approx(b, abs=1e-5)
    assert "2026-12-24 04:31:53.203 UTC" in saved_figures[1].axes[-1].get_xlabel()


def test_integer_and_enum_signals_are_steps(hil, tmp_path, short_frames, saved_figures):
    """Value tables and integer scalings hold their value to the next frame; enums are named on the y axis."""
    trace = write(tmp_path / "t.log", short_frames)
    r = hil("plot", trace, "--signals", "VehicleSpeed,GearActual,WheelForce,EngineState,DiagCode",
            "--out", tmp_path / "o.png")
    assert r.code == 0, r.err
    speed, gear, force, state, diag = [ax.get_lines()[0] for ax in saved_figures[0].axes]
    assert speed.get_drawstyle() == "default"
    assert gear.get_drawstyle() == force.get_drawstyle() == state.get_drawstyle() == "steps-post"
    ticks = {t.get_text(): v for t, v in zip(state.axes.get_yticklabels(), state.axes.get_yticks())}
    assert ticks == {"Off": 0, "Cranking": 1, "Idle": 2, "Running": 3, "OverSpeed": 4}  # no Fault (7) here
    assert set(diag.get_ydata()) == {0.0} and diag.get_drawstyle() == "steps-post"
    for line in (force, diag):  # whole numbers on the axis, a flat one too (not ±0.05)
        assert all(float(v).is_integer() for v in line.axes.get_yticks()), line.get_label()


def test_a_single_sample_is_a_marker(hil, tmp_path, short_frames, saved_figures):
    """A message seen once (a node that left, an event) is a dot, not an empty panel."""
    tcm = 0xC0  # TCM_Status
    first = next(i for i, m in enumerate(short_frames) if m.arbitration_id == tcm)
    frames = [m for i, m in enumerate(short_frames) if m.arbitration_id != tcm or i == first]
    r = hil("plot", write(tmp_path / "t.log", frames), "--signals", "GearActual,VehicleSpeed",
            "--out", tmp_path / "o.png")
    assert r.code == 0, r.err
    gear, speed = [ax.get_lines()[0] for ax in saved_figures[0].axes]
    assert len(gear.get_xdata()) == 1 and gear.get_marker() == "o"
    assert len(speed.get_xdata()) > 1 and speed.get_marker() in ("None", "", None)


def test_value_names_shown_are_the_run_from_the_lowest_and_those_taken():
    """``15: Invalid`` is a tick only where the signal takes it."""
    from hil.network import Network
    from hil.paths import DBC_DEFAULT
    from hil.traces.plot import shown_names
    gear = Network.from_file(DBC_DEFAULT).by_name["TCM_Status"].signal_info["GearActual"]
    assert shown_names(gear, [1.0]) == {0: "Neutral", 1: "Gear1", 2: "Gear2", 3: "Gear3", 4: "Gear4", 5: "Gear5",
                                        6: "Gear6"}
    assert sorted(shown_names(gear, [1.0, 15.0])) == [*range(7), 15]


def test_an_overlay_of_two_value_tables_names_each_value_by_both(hil, tmp_path, short_frames, saved_figures):
    """EngineState (2 Idle, 3 Running) over HvscState (1 Ready, 2 Degraded, 3 SafeState): a tick names
    the value in each table, not in the last one read."""
    r = hil("plot", write(tmp_path / "t.log", short_frames), "--signals", "EngineState+HvscState",
            "--out", tmp_path / "o.png")
    assert r.code == 0, r.err
    ax = saved_figures[0].axes[0]
    ticks = {v: t.get_text() for t, v in zip(ax.get_yticklabels(), ax.get_yticks())}
    assert ticks[2] == "Idle / Degraded" and ticks[3] == "Running / SafeState" and ticks[1] == "Cranking / Ready"
