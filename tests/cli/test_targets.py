"""``hil targets``: verdicts from saved tables (``--from``) and one real run (``hil validate`` saving the
tables is in tests/cli/test_validate.py)."""

from __future__ import annotations

import json

import pytest

from hil.vehicles import vehicle_names

PERFORMANCE = {"top_speed_kph": 150.0, "zero_to_60_s": 9.0, "gradeability_pct": 6.0}
FUELLED = {"combined": {"fuel_wh_per_km": 491.4, "wtw_ghg_g_per_km": 158.2, "range_km": 677.6},
           "performance": PERFORMANCE}
ELECTRIC = {"combined": {"battery_dc_wh_per_km": 171.9, "grid_ac_wh_per_km": 197.6, "wtw_ghg_g_per_km": 128.0,
                         "range_km": 324.0}, "performance": PERFORMANCE}
PLUG_IN = {"cs": {"combined": {"fuel_wh_per_km": 475.0, "range_km": 500.0}}, "cd": {"combined": {"cd_range_km": 33.8}},
           "uf_weighted": {"total_wh_per_km": 360.0, "wtw_ghg_g_per_km": 119.0}, "performance": PERFORMANCE}
GLIDER = {"combined": {"net_tractive_wh_per_km": 81.0}, "power_requirements": {"accel_11s_1500kg_kw": 30.0}}


@pytest.fixture
def saved(tmp_path):
    """A --from directory with a table for every shipped vehicle."""
    special = {"glider": GLIDER, "bev": ELECTRIC, "series-phev": PLUG_IN}
    for name in vehicle_names():
        (tmp_path / f"{name}.json").write_text(json.dumps(special.get(name, FUELLED)))
    return tmp_path


def expect_error(result, *fragments):
    assert result.code == 2, result.err
    assert result.err.startswith("hil: error: ") and len(result.err.strip().splitlines()) == 1, result.err
    for f in fragments:
        assert f in result.err, result.err


def test_one_vehicle_text(hil, saved):
    done = hil("targets", "bev", "--from", saved)
    assert done.code == 0, done.err
    rows = {line.split("  ")[0]: line for line in done.out.splitlines()}
    assert "197.6 met" in rows["energy < 370 Wh/km"] and "128 NOT MET" in rows["ghg < 120 g CO2e/km"]
    assert "not modelled" in rows["passengers 4 / > 230 L"] and "5 of 6" in rows["targets met"]


def test_all_side_by_side_within_100_columns(hil, saved):
    done = hil("targets", "--all", "--from", saved)
    assert done.code == 0, done.err
    lines = done.out.splitlines()
    assert max(map(len, lines)) <= 100
    headers = " ".join(line for line in lines if line.startswith(" "))
    judged = [n for n in vehicle_names() if n != "glider"]
    assert all(n in headers.split() for n in judged) and "glider" not in headers.split()
    assert lines[-1] == "no powertrain, not judged: glider"


def test_all_json(hil, saved):
    done = hil("targets", "--all", "--from", saved, "--json")
    assert done.code == 0, done.err
    out = json.loads(done.out)
    assert set(out) == set(vehicle_names()) - {"glider"}
    assert out["series-phev"]["energy"] == {"value": 360.0, "limit": 370.0, "sense": "below", "unit": "Wh/km",
                                            "met": True, "status": "met", "margin": 10.0,
                                            "margin_pct": pytest.approx(2.7027, 1e-4),
                                            "source": "uf_weighted.total_wh_per_km"}
    assert out["series-phev"]["range"]["value"] == pytest.approx(533.8)
    assert out["bev"]["passengers"]["met"] is None and out["bev"]["passengers"]["status"] == "not modelled"


def test_named_glider_is_shown_as_not_applicable(hil, saved):
    out = json.loads(hil("targets", "glider", "--from", saved, "--json").out)
    assert {c["status"] for c in out["glider"].values()} == {"n/a"}


@pytest.mark.parametrize("content,fragments", [
    (None, ["no saved table for conv-100kw-pl", "conv-100kw-pl.json"]),
    ("{not json", ["conv-100kw-pl.json: not a JSON table"]),
    ("[1, 2]", ["conv-100kw-pl.json: expected a JSON object", "list"]),
], ids=["missing", "garbled", "not-an-object"])
def test_bad_saved_table(hil, saved, content, fragments):
    path = saved / "conv-100kw-pl.json"
    path.unlink()
    if content is not None:
        path.write_text(content)
    expect_error(hil("targets", "--all", "--from", saved), *fragments)


@pytest.mark.parametrize("args,fragments", [
    (["nosuch", "--from", "."], ["unknown vehicle 'nosuch'"]),
    ([], ["expected vehicle NAME(s) or --all"]),
    (["bev", "--all"], ["expected vehicle NAME(s) or --all"]),
    (["bev", "--from", ".", "--no-bus"], ["--from reads saved tables"]),
    (["--all", "--set", "nosuch.key=1"], ["--set nosuch.key", "unknown key 'nosuch'"]),
], ids=["unknown-vehicle", "nothing", "both", "from-and-run-options", "bad-set"])
def test_bad_arguments(hil, args, fragments):
    expect_error(hil("targets", *args), *fragments)


@pytest.mark.slow  # conv-100kw-pl's whole table
def test_real_runs_of_cheap_vehicles_in_parallel(hil):
    done = hil("targets", "conv-100kw-pl", "glider", "--no-bus", "--json", "--jobs", "2")
    assert done.code == 0, done.err
    out = json.loads(done.out)
    assert {c["status"] for c in out["glider"].values()} == {"n/a"}
    car = out["conv-100kw-pl"]
    assert car["energy"]["met"] is False and car["energy"]["value"] == pytest.approx(491, rel=0.05)
    assert car["zero_to_60"]["met"] is True and car["top_speed"]["met"] is True
