"""``hil report``: a real (direct-path) sweep and a vehicle rendered to Markdown and readable PNGs."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def engine_sweep(tmp_path_factory):
    from hil.cli import main
    out = tmp_path_factory.mktemp("sweep") / "engine"
    code = main(["sweep", "conv-100kw", "--vary", "engine.scale=0.84,1.16", "--table", "--no-bus",
                 "--out", str(out), "--workers", "2"])
    assert code == 0
    return out


@pytest.mark.slow
def test_report_renders_validation_pareto_and_trend(hil, tmp_path, engine_sweep):
    image = pytest.importorskip("matplotlib.image")
    done = hil("report", "glider", "--sweep", engine_sweep, "--out", tmp_path / "r")
    assert done.code == 0, done.err
    text = (tmp_path / "r" / "report.md").read_text()
    assert "## Validation against the study" in text and "| glider |" in text
    assert "## Sweep engine" in text and "pareto_engine.png" in text and "trend_engine_engine_scale.png" in text
    for png in ("validation.png", "pareto_engine.png", "trend_engine_engine_scale.png"):
        pixels = image.imread(tmp_path / "r" / png)
        assert pixels.shape[0] > 200 and pixels.shape[1] > 300 and pixels.std() > 0  # drawn, not blank


def test_report_of_a_directory_that_is_no_sweep(hil, tmp_path):
    done = hil("report", "glider", "--sweep", tmp_path, "--out", tmp_path / "r")
    assert done.code == 2 and "no readable sweep results" in done.err


@pytest.mark.slow  # its fixture is a two-point sweep of full tables
def test_with_a_sweep_only_the_swept_vehicle_is_evaluated(engine_sweep):
    import argparse

    from hil.cli.report import _default_vehicles
    from hil.study.validation import load_targets
    targets = load_targets()
    args = argparse.Namespace(sweep=[str(engine_sweep)], all=False)
    assert _default_vehicles(args, targets) == ["conv-100kw"]
    every = _default_vehicles(argparse.Namespace(sweep=[str(engine_sweep)], all=True), targets)
    assert "conv-100kw" in every and "bev" in every and len(every) > 5
    assert _default_vehicles(argparse.Namespace(sweep=[], all=False), targets) == every


@pytest.mark.parametrize("key,label", [
    ("combined.fuel_wh_per_km", "combined fuel (Wh/km)"),
    ("combined.wtw_ghg_g_per_km", "combined WTW GHG (g/km)"),
    ("performance.zero_to_60_s", "performance 0–60 mph (s)"),
    ("combined.battery_dc_wh_per_km", "combined battery DC (Wh/km)"),
    ("udds.road_load_powertrain_eff_pct", "udds road load powertrain eff (%)"),
    ("set.engine.scale", "engine.scale"),
])
def test_axis_names_come_from_the_metric_names(key, label):
    from hil.study.report import metric_label
    assert metric_label(key) == label


def test_pareto_points_are_labelled_with_their_values(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from hil.study import report
    rows = [{"set.engine.scale": s, "performance.zero_to_60_s": 10 - s, "combined.fuel_wh_per_km": 500 + 100 * s}
            for s in (0.84, 1.0, 1.16)]
    texts = []
    import matplotlib.axes
    original = matplotlib.axes.Axes.annotate
    monkeypatch.setattr(matplotlib.axes.Axes, "annotate",
                        lambda self, text, *a, **k: texts.append(text) or original(self, text, *a, **k))
    assert report.plot_pareto("s1", rows, tmp_path / "p.png", vehicle="conv-100kw")
    assert texts == ["scale=0.84", "scale=1", "scale=1.16"]


def test_an_out_that_is_a_file_is_refused_without_force(hil, tmp_path):
    path = tmp_path / "report.md"
    path.write_text("mine\n")
    done = hil("report", "glider", "--out", path, "--jobs", "1")
    assert done.code == 2 and "Traceback" not in done.err and len(done.err.strip().splitlines()) == 1
    assert done.err.startswith(f"hil: error: --out {path}: a file, not a directory") and "--force" in done.err
    assert path.read_text() == "mine\n"


def test_force_replaces_a_file_at_out_with_the_report(hil, tmp_path):
    path = tmp_path / "r"
    path.write_text("old\n")
    assert hil("report", "nosuch", "--out", path, "--force").code == 2
    assert path.read_text() == "old\n"  # removed only once every input has been checked
    done = hil("report", "glider", "--out", path, "--force", "--jobs", "1")
    assert done.code == 0, done.err
    assert "| glider |" in (path / "report.md").read_text()


def test_an_out_below_a_file_is_refused(hil, tmp_path):
    (tmp_path / "f").write_text("")
    done = hil("report", "glider", "--out", tmp_path / "f" / "r", "--jobs", "1")
    assert done.code == 2 and len(done.err.strip().splitlines()) == 1
    assert done.err.startswith(f"hil: error: --out {tmp_path / 'f' / 'r'}: cannot make the directory: Not a directory")
