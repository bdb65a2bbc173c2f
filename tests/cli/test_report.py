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
