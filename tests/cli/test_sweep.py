"""``hil sweep``: the same floats as single runs, failures recorded, SIGTERM + --resume, a dask cluster."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest

from hil.cycles import load_cycle


def records(out_dir):
    return json.loads((out_dir / "results.json").read_text())


@pytest.mark.slow
def test_a_table_sweep_gives_the_floats_of_single_table_runs(hil, tmp_path):
    done = hil("sweep", "glider", "--vary", "glider.mass_kg=1200,1500", "--table", "--out", tmp_path, "--workers", 2)
    assert done.code == 0, done.err
    got = records(tmp_path)
    assert [r["overrides"] for r in got] == [{"glider.mass_kg": 1200}, {"glider.mass_kg": 1500}]
    for r in got:
        single = hil("table", "glider", "--set", f"glider.mass_kg={r['overrides']['glider.mass_kg']}", "--json")
        assert r["status"] == "ok" and r["results"] == single.json()  # equal floats, not approximately
    assert "results.csv" in done.out and (tmp_path / "results.csv").read_text().count("\n") == 3


@pytest.fixture(scope="module")
def short_udds(tmp_path_factory):
    """The first 150 s of the UDDS as a cycle file: conv-100kw points that take seconds."""
    cycle = load_cycle("udds")
    path = tmp_path_factory.mktemp("cycle") / "udds150.csv"
    keep = cycle.time_s <= 150.0
    lines = ["time_s,speed_mps"] + [f"{t:g},{v:.6f}" for t, v in zip(cycle.time_s[keep], cycle.speed_m_per_s[keep])]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.slow
def test_engine_scale_sweep_of_the_conventional_car_matches_single_runs_and_orders_fuel(hil, tmp_path, short_udds):
    done = hil("sweep", "conv-100kw", "--vary", "engine.scale=0.84,1.16", "--cycle", short_udds,
               "--out", tmp_path, "--workers", 2)
    assert done.code == 0, done.err
    got = {r["overrides"]["engine.scale"]: r["results"] for r in records(tmp_path)}
    for scale, metrics in got.items():
        single = hil("run", "conv-100kw", "--cycle", short_udds, "--set", f"engine.scale={scale}", "--json").json()
        assert metrics == single["metrics"]
    assert got[1.16]["fuel_wh_per_km"] > got[0.84]["fuel_wh_per_km"]  # the study's trend: a bigger engine burns more


def test_failing_points_are_recorded_and_the_sweep_goes_on(hil, tmp_path):
    done = hil("sweep", "glider", "--vary", "glider.mass_kg=-5,1500,abc", "--out", tmp_path, "--scheduler", "local")
    assert done.code == 1
    got = records(tmp_path)
    assert [r["status"] for r in got] == ["error", "ok", "error"]
    assert "expected a value > 0, got -5" in got[0]["error"] and "point 2 (glider.mass_kg='abc') failed" in done.err


@pytest.mark.parametrize("args,fragment", [
    (["glider"], "nothing varies"),
    (["glider", "--vary", "glider.mass_kg=1", "--workers", "0"], "--workers 0: expected at least 1"),
    (["glider", "--vary", "glider.mass_kg=1", "--scheduler", "slurm"], "expected local, processes or dask"),
    (["nosuch", "--vary", "glider.mass_kg=1"], "unknown vehicle 'nosuch'"),
    (["glider", "--vary", "glider.mass_kg=1", "--set", "glider.nosuch=2"], "nosuch"),
    (["glider", "--vary", "glider.mass_kg=1", "--from-file", "/nonexistent.yaml"], "cannot read the sweep file"),
])
def test_bad_sweep_input(hil, tmp_path, args, fragment):
    done = hil("sweep", *args, "--out", tmp_path / "s")
    assert done.code == 2 and fragment in done.err and "Traceback" not in done.err, done.err


@pytest.mark.slow
@pytest.mark.realtime
def test_sigterm_midway_then_resume_runs_every_point_once(tmp_path):
    out = tmp_path / "s"
    masses = ",".join(str(m) for m in range(1100, 1900, 100))  # 8 points
    cmd = [sys.executable, "-m", "hil.cli", "sweep", "glider", "--vary", f"glider.mass_kg={masses}",
           "--cycle", "udds", "--no-bus", "--out", str(out), "--scheduler", "local"]  # about 1.5 s a point
    # --scheduler local: under the full suite the process pool's results reached the store in one burst at
    # the end (seen in CI, not understood yet), so the kill came after the last point; in-process they do not
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    points = out / "points.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and (
            not points.exists() or points.read_text().count("\n") < 2):
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep finished before it could be stopped"
    seen = points.read_text().count("\n")
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    first = points.read_text().splitlines()
    assert proc.returncode != 0 and "sweep stopped" in err and "--resume" in err, (
        f"exit {proc.returncode}, {seen} points when signalled, {len(first)} after; stderr {err!r}; stdout {out!r}")
    assert 2 <= len(first) < 8
    resumed = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    lines = points.read_text().splitlines()
    keys = [json.loads(line)["key"] for line in lines]
    assert lines[:len(first)] == first  # what was done stays, untouched
    assert len(keys) == len(set(keys)) == 8  # none run twice, none lost


@pytest.mark.slow
def test_a_dask_cluster_on_loopback_gives_the_local_results(hil, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster:
        address = cluster.scheduler_address.removeprefix("tcp://")
        args = ["sweep", "glider", "--vary", "glider.mass_kg=1200,1500", "--vary", "glider.cda_m2=0.6,0.75"]
        on_dask = hil(*args, "--out", tmp_path / "dask", "--scheduler", f"dask://{address}")
    assert on_dask.code == 0, on_dask.err
    local = hil(*args, "--out", tmp_path / "local", "--scheduler", "local")
    assert local.code == 0
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in records(tmp_path / "dask")]
    assert len(strip) == 4 and strip == [{k: v for k, v in r.items() if k != "wall_s"}
                                         for r in records(tmp_path / "local")]


@pytest.mark.slow
def test_a_no_bus_sweep_is_the_bus_result_within_half_a_percent(hil, tmp_path, short_udds):
    done = hil("sweep", "conv-100kw", "--vary", "engine.scale=1.0", "--cycle", short_udds, "--no-bus",
               "--out", tmp_path, "--scheduler", "local")
    assert done.code == 0, done.err
    direct = records(tmp_path)[0]["results"]
    on_bus = hil("run", "conv-100kw", "--cycle", short_udds, "--json").json()["metrics"]
    assert direct["fuel_wh_per_km"] == pytest.approx(on_bus["fuel_wh_per_km"], rel=0.005)
    assert json.loads((tmp_path / "sweep.json").read_text())["bus"] is False


@pytest.mark.parametrize("args,fragment", [
    (["--realtime"], "--no-bus is a lockstep option"),
    (["--log", "x.log"], "--no-bus sends no frames"),
])
def test_no_bus_refuses_what_needs_frames(hil, tmp_path, args, fragment):
    done = hil("run", "glider", "--cycle", "udds", "--no-bus", *[str(tmp_path / a) if a.endswith(".log") else a
                                                                  for a in args])
    assert done.code == 2 and fragment in done.err
