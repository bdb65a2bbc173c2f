"""Report helpers: the Pareto front and the regen share."""

from hil.study.report import pareto_front, regen_share


def test_pareto_front_keeps_only_the_points_nothing_beats_on_both_axes():
    pts = [(8.0, 600.0), (9.0, 580.0), (9.5, 590.0), (11.0, 570.0), (12.0, 575.0)]
    assert pareto_front(pts) == [0, 1, 3]  # (9.5, 590) loses to (9, 580); (12, 575) to (11, 570)
    assert pareto_front([(300.0, 120.0), (250.0, 110.0), (200.0, 130.0)], maximise_x=True) == [0, 1]


def test_regen_share_is_recovered_over_braking_energy():
    table = {"udds": {"regen_recovered_wh_per_km": 30.0, "braking_wh_per_km": -40.0},
             "performance": {"zero_to_60_s": 9.0}, "hwfet": {"braking_wh_per_km": -10.0}}
    assert regen_share(table) == {"udds": 75.0}
