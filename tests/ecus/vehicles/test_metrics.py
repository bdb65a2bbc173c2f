"""The table helpers every vehicle's ``table`` shares: per-cycle rows and the table layout."""

from ecus.vehicles.metrics import TABLE_CYCLES, combine, cycle_rows, cycle_table


def test_cycle_rows_calls_the_row_once_per_table_cycle_in_order():
    calls = []
    rows = cycle_rows(lambda name: calls.append(name) or {"n": len(calls)})
    assert calls == ["udds", "hwfet", "us06"] == list(TABLE_CYCLES)
    assert list(rows) == calls
    assert [rows[c]["n"] for c in calls] == [1, 2, 3]


def test_cycle_table_lays_out_udds_hwfet_combined_us06():
    rows = {"us06": {"x": 3.0}, "hwfet": {"x": 2.0}, "udds": {"x": 1.0}, "extra": {"x": 9.0}}
    table = cycle_table(rows, {"x": 1.45})
    assert list(table) == ["udds", "hwfet", "combined", "us06"]
    assert table["udds"] is rows["udds"] and table["hwfet"] is rows["hwfet"] and table["us06"] is rows["us06"]
    assert table["combined"] == {"x": 1.45}


def test_a_table_from_rows_combines_55_udds_45_hwfet():
    rows = cycle_rows(lambda name: {"wh_per_km": {"udds": 100.0, "hwfet": 200.0, "us06": 1000.0}[name]})
    table = cycle_table(rows, combine(rows, ("wh_per_km",)))
    assert table["combined"]["wh_per_km"] == 0.55 * 100.0 + 0.45 * 200.0
    assert table["us06"]["wh_per_km"] == 1000.0
