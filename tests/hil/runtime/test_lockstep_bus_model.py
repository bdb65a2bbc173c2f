"""Lockstep with a modelled CAN wire: the load and latency a real bus would have, and overload."""

import pytest

from hil.buses.wire_timing import frame_bits


@pytest.fixture
def short_cycle(tmp_path):
    path = tmp_path / "short.csv"
    rows = ["time_s,speed_mps,grade"] + [f"{t},{min(t, 10) if t < 50 else 0.0},0" for t in range(61)]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_load_and_latency_at_500_kbit(hil, short_cycle):
    run = hil("run", "glider", "--cycle", short_cycle, "--bitrate", 500000, "--json").json()
    bus = run["timing"]["bus_model"]
    # glider: 6 frames every 10 ms and 4 every 100 ms (BENCH, DRIVER, HVSC, VDS status), 8 bytes, 11-bit ids
    expected = (6 * 100 + 4 * 10) * frame_bits(8, False) / 500000 * 100
    assert bus["bus_load_pct"] == pytest.approx(expected, rel=0.01)
    assert bus["frames_late"] == 0
    assert max(v["max_ms"] for v in bus["latency"].values()) <= 10 * frame_bits(8, False) / 500
    # lower identifiers win arbitration: of the HVSC's frames (all sent at its phase, 0 ms) the motor
    # command (0x0A0) waits less than the brake command (0x0A3)
    assert bus["latency"]["HVSC_MotorCmd"]["mean_ms"] < bus["latency"]["HVSC_BrakeCmd"]["mean_ms"]


def test_a_frame_is_late_when_the_wire_finishes_it_after_its_receivers_took_it(hil, short_cycle):
    # at 200 kbit/s the HVSC's burst at 0 ms (up to 5 frames every 100 ms, 0.555 ms each) outlasts the
    # 2 ms until the actuators' phase, though the load is only 43 %: the last frames are late
    bus = hil("run", "glider", "--cycle", short_cycle, "--bitrate", 200000, "--json").json()["timing"]["bus_model"]
    assert bus["bus_load_pct"] < 50 and bus["frames_late"] > 0
    assert bus["latency"]["HVSC_Status"]["max_ms"] > 2.0


def test_an_overloaded_bus_shows_it(hil, short_cycle):
    done = hil("run", "glider", "--cycle", short_cycle, "--bitrate", 50000, "--json")
    assert done.code == 0  # a model's verdict on the bitrate, not a failed run
    timing = done.json()["timing"]
    bus = timing["bus_model"]
    assert bus["bus_load_pct"] > 100 and bus["frames_late"] > 0 and timing["bus_overloaded"] is True
    assert bus["latency"]["VDS_Status"]["max_ms"] > 1000  # the lowest priority starves
    [line] = done.err.splitlines()  # one warning line, the run's --json on stdout untouched
    assert line.startswith(f"hil: warning: the modelled bus at 50000 bit/s is overloaded ({bus['bus_load_pct']:g} %")


def test_a_bus_below_full_load_is_not_overloaded_and_says_nothing(hil, short_cycle):
    done = hil("run", "glider", "--cycle", short_cycle, "--bitrate", 500000)
    assert done.code == 0 and "hil: warning" not in done.err + done.out and "bus_overloaded" in done.out
    timing = hil("run", "glider", "--cycle", short_cycle, "--bitrate", 500000, "--json").json()["timing"]
    assert timing["bus_overloaded"] is False
    assert "bus_overloaded" not in hil("run", "glider", "--cycle", short_cycle, "--json").json()["timing"]


def test_bad_bitrate(hil, short_cycle):
    result = hil("run", "glider", "--cycle", short_cycle, "--bitrate", 0)
    assert result.code == 2 and "--bitrate 0" in result.err
