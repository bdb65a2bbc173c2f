"""``hil validate``: the document, the saved tables and the verdict (one real run of the glider), and the
pieces that need no run (the charge-balance line of a hybrid's table)."""

import json

import pytest

from hil.cli.validate import _balance_lines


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
