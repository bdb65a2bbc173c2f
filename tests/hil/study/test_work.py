"""The work report of ``hil validate``'s jobs (hil/study/work.py, tools/validate-work): runs by purpose,
their simulated seconds, and the runs that repeat an earlier one."""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import pytest

from hil.cli.validate import validate_jobs
from hil.study.tables import vehicle_table
from hil.study.work import JobWork, RunWork, WorkBench
from hil.vehicles import load_vehicle


def test_the_summary_adds_up_each_purpose_and_finds_a_repeated_run():
    work = JobWork([RunWork("cs", "udds", 1369.0, True, 0.5, 20.0), RunWork("cs", "udds", 1369.0, True, 0.55, 21.0),
                    RunWork("cs", "udds", 1369.0, True, 0.5, 19.0), RunWork("cd", "udds", 1369.0, True, 0.5, 1.0),
                    RunWork("cd", "udds", 1369.0, False, 0.95, 10.0)],
                   {"cs": 60.0, "bound": 2.0})
    rows = work.summary()
    assert rows["cs"] == {"runs": 3, "sim_s": 3 * 1369.0, "cpu_s": 60.0}
    assert rows["bound"] == {"runs": 0, "sim_s": 0.0, "cpu_s": 2.0}
    assert rows["repeated"] == {"runs": 2, "sim_s": 2 * 1369.0, "cpu_s": 20.0}  # same start, not the path
    assert rows["total"] == {"runs": 5, "sim_s": 5 * 1369.0, "cpu_s": 62.0}


def test_a_procedures_runs_carry_its_purpose_and_the_rest_are_forward():
    vehicle = load_vehicle("conv-100kw")
    work = JobWork()
    bench = WorkBench(vehicle, bus=False, work=work)
    vehicle.performance(bench)
    launch = bench.make_cycle("launch", [0.0, 5.0], [3.0, 3.0])
    bench.run(launch)
    bench.run(launch)
    assert [(r.purpose, r.cycle, r.sim_s, r.bus) for r in work.runs] == [
        ("performance", "acceleration", 40.0, False), ("forward", "launch", 5.0, False),
        ("forward", "launch", 5.0, False)]
    assert work.summary()["repeated"]["runs"] == 1 and work.cpu_s["performance"] > 0.0


def test_the_jobs_are_validates_tables_and_variants_and_take_a_recording_bench():
    keys = [key for key, _, _ in validate_jobs(["conv-100kw", "bev"], {"conv-100kw": {}})]
    assert sorted(keys) == [("table", "bev", ""), ("table", "conv-100kw", ""),
                            ("variant", "conv-100kw", "as published")]
    work = JobWork()
    done = vehicle_table(load_vehicle("glider"), bench_type=functools.partial(WorkBench, work=work))
    assert isinstance(done.bench, WorkBench) and work.runs == []  # the glider's table runs nothing
    assert done.table["udds"]["net_tractive_wh_per_km"] == pytest.approx(68.0, rel=0.1)


def test_the_tool_lists_validates_jobs_and_refuses_an_unknown_one():
    tool = Path(__file__).resolve().parents[3] / "tools" / "validate-work"
    listed = subprocess.run([sys.executable, str(tool), "--list"], capture_output=True, text=True, timeout=120)
    assert listed.returncode == 0 and {"pttr-phev", "pttr-phev:ECMS", "glider"} <= set(listed.stdout.split("\n"))
    bad = subprocess.run([sys.executable, str(tool), "no-such-car"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "unknown job 'no-such-car'" in bad.stderr
