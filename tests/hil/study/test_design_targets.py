"""Design targets: the shipped file, the pure verdict on constructed tables, the renderers."""

from __future__ import annotations

import math

import pytest

from hil.study import design_targets as dt
from hil.errors import HilError

PERFORMANCE = {"top_speed_kph": 150.0, "zero_to_60_s": 9.0, "gradeability_pct": 3.0}


@pytest.fixture(scope="module")
def design():
    return dt.load()


def checks(table, design):
    v = dt.verdict(table, design)
    return v, {c.target.key: c for c in v.checks}


def test_shipped_file_has_the_targets_of_vehicles_md(design):
    limits = {t.key: (t.sense, t.limit, t.unit) for t in design.targets}
    assert limits == {"energy": ("below", 370.0, "Wh/km"), "ghg": ("below", 120.0, "g CO2e/km"),
                      "range": ("above", 320.0, "km"), "top_speed": ("above", 135.0, "km/h"),
                      "zero_to_60": ("below", 11.0, "s"), "gradeability": ("above", 3.5, "%"),
                      "passengers": (None, None, "")}
    assert [k.name for k in design.kinds] == ["plug-in", "fuelled", "electric"]


def test_fuelled_car_met_not_met_and_margins(design):
    table = {"combined": {"fuel_wh_per_km": 400.0, "wtw_ghg_g_per_km": 90.0, "range_km": 800.0},
             "performance": PERFORMANCE}
    v, c = checks(table, design)
    assert v.kind == "fuelled" and v.summary == "4 of 6"
    assert c["energy"].status == dt.NOT_MET and c["energy"].met is False
    assert c["energy"].margin == pytest.approx(-30.0) and c["energy"].margin_pct == pytest.approx(-100 * 30 / 370)
    assert c["ghg"].met and c["ghg"].margin == pytest.approx(30.0) and c["ghg"].margin_pct == pytest.approx(25.0)
    assert c["range"].met and c["range"].margin == pytest.approx(480.0)  # above: value - limit
    assert c["top_speed"].met and c["top_speed"].margin == pytest.approx(15.0)
    assert c["zero_to_60"].met and c["zero_to_60"].margin == pytest.approx(2.0)
    assert c["gradeability"].met is False and c["gradeability"].margin == pytest.approx(-0.5)
    assert c["energy"].source == "combined.fuel_wh_per_km"
    assert c["passengers"].status == dt.NOT_MODELLED and c["passengers"].met is None  # never shown as met


def test_value_at_the_limit_is_not_met(design):
    _, c = checks({"combined": {"fuel_wh_per_km": 370.0}}, design)
    assert c["energy"].status == dt.NOT_MET and c["energy"].margin == 0.0


@pytest.mark.parametrize("value", [None, "fast", math.nan, True])
def test_a_value_the_table_lacks_is_not_computed_never_met(design, value):
    combined = {"fuel_wh_per_km": 300.0, "wtw_ghg_g_per_km": value}
    v, c = checks({"combined": {k: x for k, x in combined.items() if x is not None}}, design)
    assert c["ghg"].status == dt.NOT_COMPUTED and c["ghg"].met is None and c["ghg"].value is None
    assert c["top_speed"].status == dt.NOT_COMPUTED  # no performance section at all
    assert v.summary == "1 of 1"


def test_plug_in_uses_uf_weighted_energy_and_ghg_and_cd_plus_cs_range(design):
    table = {"cs": {"combined": {"fuel_wh_per_km": 475.0, "wtw_ghg_g_per_km": 117.0, "range_km": 500.0}},
             "cd": {"combined": {"cd_range_km": 33.8, "grid_ac_wh_per_km": 193.0}},
             "uf_weighted": {"total_wh_per_km": 360.0, "wtw_ghg_g_per_km": 121.0, "fuel_wh_per_km": 280.0},
             "performance": PERFORMANCE}
    v, c = checks(table, design)
    assert v.kind == "plug-in"
    assert (c["energy"].value, c["energy"].met) == (360.0, True)
    assert (c["ghg"].value, c["ghg"].met) == (121.0, False)
    assert c["range"].value == pytest.approx(533.8)
    assert c["range"].source == "cd.combined.cd_range_km + cs.combined.range_km"


def test_plug_in_range_is_not_computed_when_one_part_is_missing(design):
    _, c = checks({"uf_weighted": {"total_wh_per_km": 300.0}, "cs": {"combined": {"range_km": 500.0}}}, design)
    assert c["range"].status == dt.NOT_COMPUTED


def test_bev_energy_is_grid_ac(design):
    table = {"combined": {"battery_dc_wh_per_km": 171.9, "grid_ac_wh_per_km": 197.6, "wtw_ghg_g_per_km": 128.0,
                          "range_km": 324.0}, "performance": PERFORMANCE}
    v, c = checks(table, design)
    assert v.kind == "electric"
    assert c["energy"].value == 197.6 and c["energy"].source == "combined.grid_ac_wh_per_km"
    assert c["range"].met and c["ghg"].met is False


def test_no_powertrain_is_not_applicable(design):
    glider = {"combined": {"net_tractive_wh_per_km": 81.0}, "power_requirements": {"accel_11s_1500kg_kw": 30.0}}
    v = dt.verdict(glider, design)
    assert v.kind is None and v.summary == dt.NOT_APPLICABLE
    assert {c.status for c in v.checks} == {dt.NOT_APPLICABLE}


def test_json_shape(design):
    out = dt.as_json({"car": dt.verdict({"combined": {"fuel_wh_per_km": 400.0}}, design)})
    assert set(out["car"]) == {t.key for t in design.targets}
    assert out["car"]["energy"] == {"value": 400.0, "limit": 370.0, "sense": "below", "unit": "Wh/km", "met": False,
                                    "status": "NOT MET", "margin": -30.0, "margin_pct": pytest.approx(-8.108, 1e-3),
                                    "source": "combined.fuel_wh_per_km"}


def test_text_wraps_within_100_columns_and_markdown_bolds_not_met(design):
    car = dt.verdict({"combined": {"fuel_wh_per_km": 400.0, "range_km": 700.0}}, design)
    verdicts = {f"vehicle-number-{i}": car for i in range(9)}
    lines = dt.text_lines(verdicts)
    assert max(map(len, lines)) <= 100
    assert sum(line.lstrip().startswith("vehicle-number-0") for line in lines) == 1
    assert all(any(name in line for line in lines) for name in verdicts)
    md = dt.markdown_lines(verdicts)
    assert md[0].startswith("| target | vehicle-number-0 |") and "400 **NOT MET**, -30 (-8.1 %)" in md[3]
    assert "| range, combined > 320 km | 700 met, +380 (+119 %)" in "\n".join(md)


@pytest.mark.parametrize("text,fragment", [
    ("targets: {}\nkinds: []\n", "targets: expected a mapping of targets"),
    ("targets: {e: {label: E, unit: x, sense: under, limit: 1}}\nkinds: [{name: k, when: a, sources: {e: a}}]\n",
     "targets.e.sense: expected below or above"),
    ("targets: {e: {label: E, unit: x, sense: below, limit: one}}\nkinds: [{name: k, when: a, sources: {e: a}}]\n",
     "targets.e.limit"),
    ("targets: {e: {label: E, unit: x, sense: below, limit: 1}}\nkinds: [{name: k, when: a, sources: {}}]\n",
     "kinds[0].sources: expected a path for each modelled target: e"),
    ("targets: {e: {label: E, unit: x, sense: below, limit: 1, extra: 2}}\nkinds: [{name: k, when: a, sources: {}}]\n",
     "targets.e: expected keys"),
    ("targets: [\n", "cannot read design targets"),
], ids=["empty", "sense", "limit", "sources", "unknown-key", "garbled"])
def test_bad_design_targets_file_names_the_key(tmp_path, text, fragment):
    path = tmp_path / "t.yaml"
    path.write_text(text)
    with pytest.raises(HilError) as err:
        dt.load(path)
    assert str(path) in str(err.value) and fragment in str(err.value)
