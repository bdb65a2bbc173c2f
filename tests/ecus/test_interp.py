"""ecus.interp: the scalar table lookup equals np.interp bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from ecus.interp import Table1D
from ecus.hvsc.parallel_modes import min_bsfc_line
from hil.vehicles import load_vehicle


def _probes(xs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    span = xs[-1] - xs[0]
    inside = rng.uniform(xs[0] - 0.1 * span, xs[-1] + 0.1 * span, 20_000)
    return np.concatenate([inside, xs, np.nextafter(xs, np.inf), np.nextafter(xs, -np.inf)])


@pytest.mark.parametrize("seed", [0, 1])
def test_a_table_equals_np_interp_everywhere(seed):
    rng = np.random.default_rng(seed)
    xs = np.sort(rng.uniform(-50.0, 700.0, 61))
    ys = rng.normal(100.0, 40.0, 61)
    table = Table1D(xs, ys)
    for x in _probes(xs, rng):
        assert table(float(x)) == float(np.interp(x, xs, ys))


def test_the_bsfc_line_lookup_equals_np_interp():
    line = min_bsfc_line(load_vehicle("pttr-hev").params.engine)
    table = Table1D(line.speed_rad_per_s, line.torque_nm)
    for x in _probes(line.speed_rad_per_s, np.random.default_rng(2)):
        assert table(float(x)) == float(np.interp(x, line.speed_rad_per_s, line.torque_nm))


def test_a_table_needs_matching_values():
    with pytest.raises(ValueError):
        Table1D([1.0, 2.0], [1.0])
    assert Table1D([3.0], [7.0])(0.0) == Table1D([3.0], [7.0])(9.0) == 7.0
