"""``hil validate``'s document pieces that need no run: the charge-balance line of a hybrid's table."""

from hil.cli.validate import _balance_lines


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
