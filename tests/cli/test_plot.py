"""``hil plot``: one run drawn as a readable PNG; bad output paths and plot-less vehicles are input errors."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("matplotlib")
from matplotlib.image import imread  # noqa: E402

import hil.cli.plot as plot_cli  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def short_cycle(tmp_path: Path) -> Path:
    """60 s: rest 5 s, ramp to 15 m/s by 20 s, hold to 45 s, stop by 55 s, rest."""
    t = np.arange(61.0)
    v = np.interp(t, [0, 5, 20, 45, 55, 60], [0, 0, 15, 15, 0, 0])
    path = tmp_path / "short.csv"
    path.write_text("time_s,speed_mps\n" + "".join(f"{a:g},{b:g}\n" for a, b in zip(t, v)))
    return path


@pytest.mark.parametrize("name", ["conv-100kw", "glider"])
def test_plot_writes_a_readable_png(hil, short_cycle: Path, tmp_path: Path, name: str) -> None:
    out = tmp_path / f"{name}.png"
    r = hil("plot", name, "--cycle", short_cycle, "--out", out)
    assert r.code == 0, r.err
    data = out.read_bytes()
    assert data[:8] == PNG_SIGNATURE and len(data) > 20_000
    assert imread(out).shape[0] > 500


@pytest.mark.parametrize("out", ["plot.pdf", "plot", "missing/plot.png"])
def test_bad_out_path_is_an_input_error(hil, short_cycle: Path, tmp_path: Path, out: str) -> None:
    r = hil("plot", "glider", "--cycle", short_cycle, "--out", tmp_path / out)
    assert r.code == 2 and "hil: error: --out" in r.err
    assert not (tmp_path / out).exists()


def test_vehicle_without_plot_is_an_input_error(hil, monkeypatch, short_cycle: Path, tmp_path: Path) -> None:
    monkeypatch.setattr(plot_cli, "load", lambda args: (SimpleNamespace(name="bare"), None))
    r = hil("plot", "bare", "--cycle", short_cycle, "--out", tmp_path / "p.png")
    assert r.code == 2 and "hil: error: vehicle 'bare'" in r.err and "no plot method" in r.err
