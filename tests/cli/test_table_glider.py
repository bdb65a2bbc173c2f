"""``hil table glider`` against the study, ``hil list`` and ``hil validate``."""

from hil.study.validation import compare, load_targets


def test_glider_table_within_the_study_tolerance(hil):
    result = hil("table", "glider", "--json")
    assert result.code == 0
    rows = compare(load_targets()["glider"], result.json())
    assert len(rows) == 24
    bad = [(r.section, r.metric, r.study, r.ours) for r in rows if not r.ok]
    assert not bad


def test_glider_table_has_power_requirements(hil):
    req = hil("table", "glider", "--json").json()["power_requirements"]
    assert set(req) == {"accel_11s_1500kg_kw", "accel_8s_1500kg_kw", "grade_3p5_60mph_gvwr_kw",
                        "grade_6_60mph_gvwr_kw", "cruise_85mph_gvwr_kw"}
    assert req["accel_8s_1500kg_kw"] > req["accel_11s_1500kg_kw"] > 0
    assert req["grade_6_60mph_gvwr_kw"] > req["grade_3p5_60mph_gvwr_kw"] > 0


def test_set_changes_the_table(hil):
    light = hil("table", "glider", "--json", "--set", "glider.mass_kg=1000").json()
    base = hil("table", "glider", "--json").json()
    assert light["udds"]["positive_wh_per_km"] < base["udds"]["positive_wh_per_km"]


def test_human_table(hil):
    result = hil("table", "glider")
    assert result.code == 0
    assert "net_tractive_wh_per_km" in result.out and "combined" in result.out and "power_requirements" in result.out


def test_list(hil):
    out = hil("list").out
    assert "glider" in out and "udds" in out and "hwfet" in out and "us06" in out


def test_compare_rules():
    target = {"tolerance": 0.05, "udds": {"fuel_wh_per_km": 100.0, "idle_pct": 10.0},
              "performance": {"top_speed_kph_min": 135, "zero_to_60_s": 9.0}}
    ours = {"udds": {"fuel_wh_per_km": 104.0, "idle_pct": 11.5}, "performance": {"top_speed_kph": 130, "zero_to_60_s": 9.4}}
    verdict = {(r.section, r.metric): r.ok for r in compare(target, ours)}
    assert verdict == {("udds", "fuel_wh_per_km"): True, ("udds", "idle_pct"): False,
                       ("performance", "top_speed_kph"): False, ("performance", "zero_to_60_s"): True}
    missing = compare({"tolerance": 0.1, "us06": {"x": 1.0}}, {})
    assert not missing[0].ok and missing[0].error == "missing"
