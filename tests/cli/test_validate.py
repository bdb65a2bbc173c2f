"""``hil validate``: the document, the saved tables and the verdict (one real run of the glider), and the
pieces that need no run (the charge-balance line of a hybrid's table)."""

import json

import pytest

from hil.cli.validate import _balance_lines, _bound_lines, _size_lines


@pytest.mark.slow
def test_validate_writes_the_document_saves_the_tables_and_ends_with_the_verdict(hil, tmp_path):
    out = tmp_path / "v" / "validation.md"
    done = hil("validate", "glider", "--out", out, "--strict", "--jobs", "1")
    assert done.code == 0, done.err
    text = out.read_text()
    assert "## glider" in text and "24 of 24 values within tolerance" in text
    assert "| udds | 0 |" in text  # forward run, no trace misses
    assert "## Design targets" in text and text.rstrip().endswith("No vehicle with a powertrain.")
    results = tmp_path / "v" / "results"
    table = json.loads((results / "glider.json").read_text())
    assert table["combined"]["net_tractive_wh_per_km"] == pytest.approx(81.0, rel=0.015)
    assert hil("targets", "glider", "--from", results).code == 0


def test_charge_balance_line_flags_a_run_that_did_not_balance():
    table = {"udds": {"charge_balance_pct": 0.91, "charge_balance_iterations": 1},
             "hwfet": {"charge_balance_pct": -3.4, "charge_balance_iterations": 8},
             "combined": {"fuel_wh_per_km": 500.0}}
    [line, _] = _balance_lines(table)
    assert "udds +0.91 % (1 run)," in line and "hwfet -3.40 % (8 runs) **not balanced**" in line
    assert "combined" not in line


def test_plug_in_cs_sections_are_read_and_a_car_without_balance_has_no_line():
    [line, _] = _balance_lines({"cs": {"us06": {"charge_balance_pct": 0.48}}, "cd": {"udds": {}}})
    assert line.endswith("cs.us06 +0.48 %.")
    assert _balance_lines({"udds": {"fuel_wh_per_km": 700.0, "charge_balance_pct": None}}) == []


def test_the_fuel_bound_sits_beside_ours_and_the_study_and_a_study_figure_below_it_is_flagged():
    table = {"cs": {"udds": {"fuel_wh_per_km": 500.0}},
             "fuel_bound": {"udds": {"fuel_wh_per_km": 450.0, "engine_shaft_wh_per_km": 170.0},
                            "hwfet": {"fuel_wh_per_km": 440.0}}}
    variant = {"cs": {"udds": {"fuel_wh_per_km": 454.5}}}
    other_engine = {"cs": {"udds": {"fuel_wh_per_km": 520.0}}, "fuel_bound": {"udds": {"fuel_wh_per_km": 500.0}}}
    lines = _bound_lines(table, {"cs": {"udds": {"fuel_wh_per_km": 396.0}, "hwfet": {"fuel_wh_per_km": 435.0}}},
                         {"ECMS": variant, "as published": other_engine})
    assert "| cycle | least fuel (Wh/km) | its engine shaft energy (Wh/km) | ours | over least | ECMS | over least" \
           " | as published | over least | study | over least | |" in lines
    assert ("| udds | 450.0 | 170 | 500 | +11.1 % | 454.5 | +1.0 % | 520 | +4.0 % | 396 | -12.0 % | "
            "**study below the least fuel** |") in lines     # a variant over its own components' bound
    assert "| hwfet | 440.0 | — | — | — | — | — | — | — | 435 | -1.1 % |  |" in lines  # within the models' 3 %
    assert _bound_lines({"udds": {}}, {}) == []


def test_size_section_reports_the_trend_and_flags_a_reversal():
    def res(fuel):
        return {"table": {c: {"fuel_wh_per_km": f} for c, f in zip(("udds", "hwfet", "us06", "combined"), fuel)}}
    results = {"conv-84kw": res((700, 470, 690, 600)), "conv-100kw": res((770, 500, 720, 650)),
               "conv-116kw": res((840, 540, 700, 700))}
    text = "\n".join(_size_lines(results))
    assert "## Engine size" in text and "E10 base SI" in text and "B20" not in text
    assert "| udds | 700 | 770 | 840 | +20.0 % | +37.4 % | yes |" in text
    assert "| us06 | 690 | 720 | 700 | +1.4 % | — | **no** |" in text
    assert _size_lines({"conv-84kw": res((1, 2, 3, 4))}) == []


def test_forward_runs_reuse_a_hybrids_kept_charge_balanced_runs_and_run_the_rest():
    """A hybrid's table keeps its charge-balanced runs (``cs_runs``): those are the forward runs, not run
    again; a car without them (conventional: the bench keeps its table's runs) asks the bench."""
    from hil.cli.validate import RUN_CYCLES, forward_runs

    class FakeBench:
        def __init__(self):
            self.asked = []

        def run(self, cycle):
            self.asked.append(cycle)
            return f"bench {cycle}"

    class Hybrid:
        cs_runs = {c: f"kept {c}" for c in RUN_CYCLES}

    bench = FakeBench()
    assert forward_runs(Hybrid(), bench) == {c: f"kept {c}" for c in RUN_CYCLES} and bench.asked == []
    assert forward_runs(object(), bench) == {c: f"bench {c}" for c in RUN_CYCLES} and bench.asked == list(RUN_CYCLES)
