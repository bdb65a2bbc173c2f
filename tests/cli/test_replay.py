"""``hil replay``: the same HVSC reproduces its recorded frames; a changed calibration diverges."""

from __future__ import annotations

import pytest

from hil.dut import DUT_FAILURE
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


def test_a_replayed_dut_the_plant_rejects_exits_3(hil, trace, monkeypatch):
    """The replayed HVSC never sends HVSC_EngineCmd: the ECM's command supervision reacts, and the
    DUT verdict's code comes before the divergence's 1."""
    import hil.cli.replay as cli_replay
    from types import SimpleNamespace

    real = cli_replay.load_vehicle

    def load_vehicle(name, overrides=None):
        vehicle = real(name, overrides)

        def build_ecus(cycle):
            ecus = list(vehicle.build_ecus(cycle))
            hvsc = next(e for e in ecus if e.node == "HVSC")
            mute = SimpleNamespace(node="HVSC", period_s=hvsc.period_s, rx=hvsc.rx, step=hvsc.step,
                                   tx={k: v for k, v in hvsc.tx.items() if k != "HVSC_EngineCmd"})
            return [mute if e is hvsc else e for e in ecus]
        return SimpleNamespace(name=vehicle.name, build_ecus=build_ecus)
    monkeypatch.setattr(cli_replay, "load_vehicle", load_vehicle)
    r = hil("replay", trace, "--json")
    assert r.code == DUT_FAILURE, r.err
    v = r.json()["verdict"]
    assert v["failed"] and [x["node"] for x in v["nodes"]["HVSC"]["reactions"]] == ["ECM"]
    assert "hil: error: the device under test failed: HVSC: ECM engine to idle torque at 0.032 s" in r.err
    assert r.json()["messages"]["HVSC_EngineCmd"]["missing"] == 3001


def test_a_clean_replay_has_a_passing_verdict_on_the_terminal(hil, trace):
    r = hil("replay", trace)
    assert r.code == 0, r.err
    # 3001 recorded frames each of HVSC_EngineCmd and HVSC_BrakeCmd; those of the last tick reach no receiver
    assert "  DUT HVSC: 6000 frames received, rejected: none;" in r.out
