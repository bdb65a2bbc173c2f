"""Sweep points, their records and the store that makes a sweep resumable."""

from __future__ import annotations

import json

import pytest

from hil.errors import HilError
from hil.study.sweep import Job, Point, expand, flatten, load_sweep_file, parse_vary, run_point
from hil.study.sweep_exec import SweepStore, executor


def test_vary_values_are_yaml_scalars_and_the_product_varies_the_first_key_slowest():
    vary = parse_vary(["engine.scale=0.84,1.0", "engine.fuel=E10,E85"])
    assert vary == {"engine.scale": [0.84, 1.0], "engine.fuel": ["E10", "E85"]}
    points = expand(vary)
    assert [p.key for p in points] == ["engine.scale=0.84,engine.fuel='E10'", "engine.scale=0.84,engine.fuel='E85'",
                                       "engine.scale=1.0,engine.fuel='E10'", "engine.scale=1.0,engine.fuel='E85'"]
    assert [p.index for p in points] == [0, 1, 2, 3]


def test_vary_values_in_scientific_notation_are_floats():
    assert parse_vary(["glider.crr=9e-3,1e-2", "glider.mass_kg=1.6e3"]) == {"glider.crr": [0.009, 0.01],
                                                                          "glider.mass_kg": [1600.0]}


def test_a_sweep_file_reads_scientific_notation_as_floats(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("vehicle: glider\nvary:\n  glider.crr: [9e-3, 1e-2]\nset:\n  glider.mass_kg: 1.6e3\n")
    spec = load_sweep_file(path)
    assert spec["vary"] == {"glider.crr": [0.009, 0.01]} and spec["set"] == {"glider.mass_kg": 1600.0}


@pytest.mark.parametrize("items,fragment", [
    (["engine.scale"], "expected key.path=v1,v2"),
    (["engine.scale=1,,2"], "expected key.path=v1,v2"),
    (["a=1", "a=2"], "--vary a: given twice"),
])
def test_bad_vary(items, fragment):
    with pytest.raises(HilError, match=fragment):
        parse_vary(items)


def test_sweep_file(tmp_path):
    good = tmp_path / "s.yaml"
    good.write_text("vehicle: glider\nvary:\n  glider.mass_kg: [1200, 1500]\nset:\n  glider.crr: 0.008\n")
    assert load_sweep_file(good)["vary"] == {"glider.mass_kg": [1200, 1500]}
    bad = tmp_path / "bad.yaml"
    bad.write_text("vehicle: glider\nvary:\n  glider.mass_kg: 1200\n")
    with pytest.raises(HilError, match="expected a non-empty list"):
        load_sweep_file(bad)
    bad.write_text("vary: {a: [1]}\nworkers: 3\n")
    with pytest.raises(HilError, match="unknown key"):
        load_sweep_file(bad)


def test_a_failing_point_is_a_record_not_an_exception(dbc_path):
    record = run_point(Job("glider", None, str(dbc_path)), Point(3, (("glider.mass_kg", -5),)))
    assert record["status"] == "error" and "glider.mass_kg" in record["error"] and record["index"] == 3


@pytest.mark.slow  # a full UDDS
def test_a_point_on_a_cycle_is_a_record_of_its_results(dbc_path):
    record = run_point(Job("glider", "udds", str(dbc_path)), Point(0, (("glider.mass_kg", 1500),)))
    assert record["status"] == "ok" and record["trace_misses"] == {"udds": 0}
    assert record["results"]["net_tractive_wh_per_km"] > 0


def test_flatten():
    assert flatten({"udds": {"a": 1, "b": {"c": 2}}, "d": 3}) == {"udds.a": 1, "udds.b.c": 2, "d": 3}


def test_store_resumes_past_a_torn_line(tmp_path):
    spec = {"vehicle": "glider", "vary": {"a": [1, 2, 3]}}
    points = expand(spec["vary"])
    store = SweepStore(tmp_path, spec, resume=False)
    store.add({"index": 0, "key": points[0].key, "overrides": {"a": 1}, "status": "ok", "results": {"x": 1.5},
               "wall_s": 0.1})
    store.close()
    with open(tmp_path / "points.jsonl", "a") as f:
        f.write('{"index": 1, "key": "a=2", "ov')  # killed mid-write
    with pytest.raises(HilError, match="already holds sweep results"):
        SweepStore(tmp_path, spec, resume=False)
    with pytest.raises(HilError, match="holds a different sweep"):
        SweepStore(tmp_path, {**spec, "vary": {"a": [9]}}, resume=True)
    resumed = SweepStore(tmp_path, spec, resume=True)
    assert set(resumed.done) == {points[0].key}
    resumed.add({"index": 1, "key": points[1].key, "overrides": {"a": 2}, "status": "error", "error": "boom",
                 "wall_s": 0.1})
    resumed.close()
    lines = [json.loads(line) for line in (tmp_path / "points.jsonl").read_text().splitlines()]
    assert [r["key"] for r in lines] == [points[0].key, points[1].key]
    records = resumed.write_table(points)
    assert [r["index"] for r in records] == [0, 1]
    csv_lines = (tmp_path / "results.csv").read_text().splitlines()
    assert csv_lines[0].split(",")[:4] == ["index", "set.a", "status", "error"] and len(csv_lines) == 3


def test_unknown_scheduler():
    with pytest.raises(HilError, match="expected local, processes or dask://HOST:PORT"):
        executor("slurm")
