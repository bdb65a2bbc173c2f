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


def _marker_vertices(marker: str):
    from matplotlib.markers import MarkerStyle
    style = MarkerStyle(marker)
    return style.get_path().transformed(style.get_transform()).vertices.tolist()


def test_validation_figure_marks_one_sided_limits(tmp_path, saved_figures):
    """A ``_min`` target passes at any value above it: +155 % is no error within a tolerance, so its dot is
    a one-sided marker with its own legend entry, not a green dot like the ±5 % rows."""
    import pytest
    pytest.importorskip("matplotlib")
    from hil.study.report import plot_validation
    from hil.study.validation import compare
    target = {"tolerance": 0.05, "udds": {"fuel_wh_per_km": 100.0},
              "performance": {"zero_to_60_s": 9.1, "gradeability_pct_min": 6, "top_speed_kph_min": 160}}
    ours = {"udds": {"fuel_wh_per_km": 102.0}, "performance": {"zero_to_60_s": 9.3, "gradeability_pct": 15.3,
                                                              "top_speed_kph": 150.0}}
    plot_validation({"conv-100kw": compare(target, ours)}, tmp_path / "v.png")
    (ax,) = saved_figures[0].axes
    points = {}  # x of each point -> (marker vertices, colour)
    for coll in ax.collections:
        for (x, _), colour in zip(coll.get_offsets().tolist(), coll.get_facecolors().tolist() * len(coll.get_offsets())):
            points[round(x, 1)] = (coll.get_paths()[0].vertices.tolist(), tuple(colour))
    grade, top, fuel = points[155.0], points[-6.2], points[2.0]
    assert grade[0] == top[0] != fuel[0] == _marker_vertices("o")
    assert grade[1] == fuel[1] != top[1]  # within (green) and outside (red) as the others
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("one-sided limit") for t in legend), legend
