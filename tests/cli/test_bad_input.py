"""Bad input: one clear message naming the file/key, exit code 2, no traceback."""

import subprocess
import sys
from pathlib import Path

import pytest

from hil.paths import DBC_DEFAULT


def expect_error(result, *fragments):
    assert result.code == 2, result.err
    assert result.err.startswith("hil: error: ")
    assert "Traceback" not in result.err
    assert len(result.err.strip().splitlines()) == 1
    for f in fragments:
        assert f in result.err, result.err


def test_unknown_vehicle(hil):
    expect_error(hil("run", "nosuch", "--cycle", "udds"), "unknown vehicle 'nosuch'", "glider")


def test_unknown_cycle(hil):
    expect_error(hil("run", "glider", "--cycle", "nosuch"), "unknown cycle 'nosuch'", "udds")


@pytest.mark.parametrize("text,fragments", [
    ("", ["empty cycle file"]),
    ("time_s,grade\n0,0\n1,0\n", ["missing column(s) speed_mps"]),
    ("time_s,speed_mps,grade\n0,0,0\n1,fast,0\n", ["line 3", "non-numeric"]),
    ("time_s,speed_mps,grade\n0,0,0\n1,-2,0\n", ["line 3", "negative speed_mps -2"]),
    ("time_s,speed_mps,grade\n0,0,0\n1,1,0\n1,2,0\n", ["line 4", "time_s 1 is not greater"]),
    ("time_s,speed_mps,grade\n0,0,0\n", ["at least two samples"]),
    ("time_s,speed_mps,grade\n0,0,0\n1,2\n", ["line 3", "2 fields, expected 3"]),
    ("time_s,speed_mps,grade\n-1,0,0\n0,0,0\n1,1,0\n", ["line 2", "negative time_s -1", "count from 0"]),
    ("time_s,speed_mps\n0,0\n1,nan\n", ["line 3", "speed_mps nan is not a finite number"]),
    ("time_s,speed_mps\n0,0\ninf,1\n", ["line 3", "time_s inf is not a finite number"]),
    ("time_s,speed_mps,grade\n0,0,0\n1,1,-inf\n", ["line 3", "grade -inf is not a finite number"]),
], ids=["empty", "missing-column", "non-numeric", "negative-speed", "time-not-increasing", "one-row", "short-row",
        "negative-time", "nan-speed", "inf-time", "inf-grade"])
def test_malformed_cycle(hil, tmp_path, text, fragments):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    expect_error(hil("run", "glider", "--cycle", path), str(path), *fragments)


def test_a_cycle_with_a_byte_order_mark_loads_as_without(hil, tmp_path):
    """Spreadsheets save UTF-8 CSV with a BOM: its header read '\\ufefftime_s', "missing column(s) time_s"."""
    plain, marked = tmp_path / "plain.csv", tmp_path / "marked.csv"
    text = "time_s,speed_mps\n0,0\n1,0.5\n2,1\n3,1\n"
    plain.write_text(text, encoding="utf-8")
    marked.write_text(text, encoding="utf-8-sig")
    assert marked.read_bytes().startswith(b"\xef\xbb\xbf")
    runs = [hil("run", "glider", "--cycle", path, "--json") for path in (plain, marked)]
    assert [r.code for r in runs] == [0, 0], runs[1].err
    assert runs[0].json()["metrics"] == runs[1].json()["metrics"]


def test_cycle_in_kmh_is_rejected(hil, tmp_path):
    """The US06 with its speed column in km/h: a unit mistake, not a cycle."""
    rows = [line.split(",") for line in (Path(__file__).parents[2] / "cycles" / "us06.csv").read_text().splitlines()]
    kmh = [rows[0]] + [[t, f"{float(v) * 3.6:.4f}", *rest] for t, v, *rest in rows[1:]]
    path = tmp_path / "us06_kmh.csv"
    path.write_text("".join(",".join(r) + "\n" for r in kmh))
    expect_error(hil("run", "glider", "--cycle", path), "speed_mps reaches 129", "km/h or mph")


def test_implausible_acceleration_is_rejected(hil, tmp_path):
    path = tmp_path / "jump.csv"
    path.write_text("time_s,speed_mps\n0,0\n1,20\n2,20\n")
    expect_error(hil("run", "glider", "--cycle", path), "20 m/s² between t = 0 and 1 s")


def test_fault_after_the_cycle_ends(hil):
    expect_error(hil("run", "glider", "--cycle", "udds", "--fault", "drop:ECM_Status@5000s"),
                 "drop:ECM_Status@5000s", "starts at 5000 s, but the run ends at 1369 s")


def test_missing_cycle_file(hil, tmp_path):
    expect_error(hil("run", "glider", "--cycle", tmp_path / "none.csv"), "cycle file not found")


def test_malformed_dbc(hil, tmp_path):
    path = tmp_path / "bad.dbc"
    path.write_text('VERSION ""\nBO_ 12 Broken: 8 X\n SG_ Sig : 0|xx@1+ (1,0) [0|1] "" Y\n')
    expect_error(hil("run", "glider", "--cycle", "udds", "--dbc", path), str(path), "not a valid DBC")


def test_empty_dbc(hil, tmp_path):
    path = tmp_path / "empty.dbc"
    path.write_text("")
    expect_error(hil("table", "glider", "--dbc", path), str(path))


def test_dbc_missing_a_message_the_vehicle_needs(hil, tmp_path):
    text = DBC_DEFAULT.read_text()
    start = text.index("BO_ 179 MCU_Limits")
    end = text.index("\n\n", start)
    path = tmp_path / "no_limits.dbc"
    path.write_text(text[:start] + text[end + 2:])
    expect_error(hil("run", "glider", "--cycle", "udds", "--dbc", path), str(path), "MCU_Limits")


def test_missing_dbc_file(hil, tmp_path):
    expect_error(hil("run", "glider", "--cycle", "udds", "--dbc", tmp_path / "x.dbc"), "DBC file not found")


@pytest.mark.parametrize("setting,fragments", [
    ("glider.mas_kg=1600", ["glider.yaml", "unknown key 'mas_kg'", "mass_kg"]),
    ("glider.mass_kg=heavy", ["glider.mass_kg: expected float, got 'heavy'"]),
    ("glider.mass_kg=-1500", ["glider.mass_kg: expected a value > 0, got -1500"]),
    ("glider.mass_kg", ["expected key.path=value"]),
], ids=["unknown-key", "wrong-type", "negative-mass", "no-value"])
def test_bad_set(hil, setting, fragments):
    expect_error(hil("run", "glider", "--cycle", "udds", "--set", setting), *fragments)


@pytest.mark.parametrize("setting,fragments", [
    ("engine.pl_c1=.nan", ["conv-100kw-pl.yaml", "engine.pl_c1: expected a finite number, got nan"]),
    ("engine.pl_c0_kw=.inf", ["engine.pl_c0_kw: expected a finite number, got inf"]),
    ("engine.pl_c0_kw=-1e400", ["engine.pl_c0_kw: expected a finite number, got -inf"]),
    ("engine.pl_c1=nan", ["engine.pl_c1: expected float, got 'nan'"]),
], ids=["nan", "inf", "overflow", "nan-word"])
def test_a_set_float_that_is_not_finite(hil, setting, fragments):
    """Fields without a range check (the power-loss model's coefficients) took nan and inf and ran."""
    expect_error(hil("run", "conv-100kw-pl", "--cycle", "udds", "--duration", "1", "--set", setting), *fragments)


@pytest.mark.parametrize("setting", ["glider.crr=9e-3", "glider.mass_kg=1.6e3"])
def test_a_set_float_in_scientific_notation(hil, setting):
    done = hil("run", "glider", "--cycle", "udds", "--duration", "1", "--set", setting)
    assert done.code == 0, done.err


def test_unsupported_log_suffix(hil, tmp_path):
    expect_error(hil("run", "glider", "--cycle", "udds", "--log", tmp_path / "x.xyz"), "unsupported log format")


def test_console_script_prints_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "hil.cli", "run", "nosuch", "--cycle", "udds"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.startswith("hil: error: unknown vehicle") and "Traceback" not in proc.stderr


def test_dbc_with_a_start_delay_not_below_the_cycle_time(hil, tmp_path):
    path = tmp_path / "late_phase.dbc"
    path.write_text(DBC_DEFAULT.read_text().replace('"GenMsgStartDelayTime" BO_ 178 2;',
                                                   '"GenMsgStartDelayTime" BO_ 178 12;'))
    expect_error(hil("run", "glider", "--cycle", "udds", "--dbc", path), str(path), "MCU_Status",
                 "GenMsgStartDelayTime 12 ms")


@pytest.mark.parametrize("command", [["run", "glider", "--cycle", "udds"],
                                     ["ecu", "HVSC", "--vehicle", "glider"], ["gateway", "--device-channel", "x"]])
@pytest.mark.parametrize("value", ["nan", "inf", "0", "-3"])
def test_a_duration_that_is_no_number_of_seconds(hil, command, value):
    """nan compares false with everything: it passed `duration <= 0` and then ran a whole cycle."""
    expect_error(hil(*command, "--duration", value), f"--duration {float(value):g}: expected a positive number")


@pytest.mark.parametrize("command", [["run", "glider", "--cycle", "udds"],
                                     ["ecu", "HVSC", "--vehicle", "glider"], ["gateway", "--device-channel", "x"]])
@pytest.mark.parametrize("value", ["1e-9", "0.009"])
def test_a_duration_shorter_than_one_tick(hil, command, value):
    """Less than one 10 ms tick: nothing would step (hil run failed on an empty cycle, deep in the metrics)."""
    expect_error(hil(*command, "--duration", value), f"--duration {float(value):g}: shorter than one tick (0.01 s)")


@pytest.mark.parametrize("duration_s", [0.01, 0.5])
def test_a_duration_of_a_tick_or_more_runs_before_the_cycles_second_sample(hil, duration_s):
    """udds has a sample every second: a cut before the second one ran nothing (hil.cycles.truncate)."""
    done = hil("run", "glider", "--cycle", "udds", "--duration", duration_s, "--json")
    assert done.code == 0, done.err
    assert done.json()["timing"]["frames"] > 0


@pytest.mark.parametrize("value", ["nan", "inf", "-1"])
def test_a_replay_tolerance_that_is_no_finite_number(hil, value, tmp_path):
    expect_error(hil("replay", tmp_path / "t.asc", "--tolerance", value),
                 f"--tolerance {float(value):g}: expected a finite number >= 0")
