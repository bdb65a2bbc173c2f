"""``hil replay``: the same HVSC reproduces its recorded frames; a changed calibration diverges."""

from __future__ import annotations

import pytest

from tests.hil.traces.conftest import write, record


@pytest.fixture(scope="module")
def trace(tmp_path_factory):
    """30 s of conv-100kw on the UDDS (launch at 20 s), recorded as BLF with its header."""
    return write(tmp_path_factory.mktemp("replay") / "udds30.blf", record(30.0))


def test_same_hvsc_gives_zero_differences(hil, trace):
    r = hil("replay", trace, "--json")
    assert r.code == 0, r.err
    out = r.json()
    assert out["vehicle"] == "conv-100kw" and out["differences"] == 0 and out["first_divergence"] is None
    for name in ("HVSC_EngineCmd", "HVSC_BrakeCmd"):
        m = out["messages"][name]
        assert m["recorded"] == m["replayed"] == 3001 and m["missing"] == m["extra"] == 0
        assert all(s["max_abs_error"] == 0 for s in m["signals"].values())


def test_a_changed_calibration_reports_the_first_divergence(hil, trace):
    r = hil("replay", trace, "--set", "brakes.max_decel_g=0.8")
    assert r.code == 1, r.err
    assert "first divergence: HVSC_BrakeCmd.FrictionBrakeReq at t = 0.010 s" in r.out
    rows = {ln.split()[0]: ln.split()[1:] for ln in r.out.splitlines() if ln.startswith("  HVSC_")}
    assert rows["HVSC_BrakeCmd.FrictionBrakeReq"] == ["295", "0.010", "s"]
    assert rows["HVSC_EngineCmd.EngineTorqueReq"] == ["0", "-"]


def test_a_trace_without_header_needs_the_vehicle(hil, trace, tmp_path):
    import can
    log = write(tmp_path / "t.log", can.LogReader(trace))
    r = hil("replay", log)
    assert r.code == 2 and "give --vehicle NAME" in r.err
    assert hil("replay", log, "--vehicle", "conv-100kw").code == 0


@pytest.mark.realtime  # paced by the wall clock (--speed 1.0)
def test_real_time_replay_reports_frame_timing(hil, tmp_path):
    short = write(tmp_path / "t.blf", record(1.0))
    r = hil("replay", short, "--speed", "1.0", "--json")
    assert r.code == 0, r.err
    timing = r.json()["timing"]
    assert set(timing["frame_error"]) == {"p50_ms", "p99_ms", "max_ms", "frames"}
    assert timing["frame_error"]["frames"] == r.json()["frames_played"]


@pytest.mark.parametrize("speed", ["0", "-1", "fast"])
def test_bad_speed(hil, trace, speed):
    r = hil("replay", trace, "--speed", speed)
    assert r.code == 2 and "--speed" in r.err
