import itertools

import numpy as np
import pytest

from ecus.fuel_bound.dp import Options, SocGrid, solve

STEP = 0.01  # SOC grid step of these tests: every SOC change is a multiple, so interpolation is exact


def _opts(*choices):
    fuel, dsoc = zip(*choices)
    return Options(np.array(fuel, float), np.array(dsoc, float) * STEP, np.array(fuel, float) / 3.0)


def _brute_force(steps, soc_start, grid):
    """Least fuel over every sequence of choices that stays in the grid and ends at or above the start."""
    best = np.inf
    for seq in itertools.product(*(range(len(o.fuel_j)) for o in steps)):
        soc, fuel, ok = soc_start, 0.0, True
        for o, c in zip(steps, seq):
            soc += o.dsoc[c]
            fuel += o.fuel_j[c]
            ok &= grid.lo - 1e-12 <= soc <= grid.hi + 1e-12
        if ok and soc >= soc_start - 1e-12:
            best = min(best, fuel)
    return best


def test_solve_matches_brute_force_on_random_problems():
    rng = np.random.default_rng(7)
    grid = SocGrid(0.3, 0.7, 41)
    for _ in range(20):
        steps = []
        for _ in range(6):
            n = int(rng.integers(1, 4))
            steps.append(_opts(*zip(rng.uniform(0.0, 10.0, n).round(2), rng.integers(-3, 4, n))))
        try:
            sol = solve(steps, 0.5, grid)
        except ValueError:
            assert _brute_force(steps, 0.5, grid) == np.inf
            continue
        assert sol.fuel_j == pytest.approx(_brute_force(steps, 0.5, grid))
        assert sol.soc[-1] >= 0.5 - 1e-9
        assert sol.fuel_j == pytest.approx(sum(o.fuel_j[c] for o, c in zip(steps, sol.choice)))
        assert sol.shaft_j == pytest.approx(sol.fuel_j / 3.0)


def test_charge_spent_must_be_made_back():
    # electric drive (free, -2 steps) then a choice of charging: cheap +1 twice or dear +2 once
    steps = [_opts((0.0, -2)), _opts((1.0, 1), (5.0, 2)), _opts((0.0, 0), (1.0, 1))]
    sol = solve(steps, 0.5, SocGrid(0.3, 0.7, 41))
    assert sol.fuel_j == pytest.approx(2.0)
    assert list(sol.choice) == [0, 0, 1]
    assert sol.soc[-1] == pytest.approx(0.5)


def test_the_window_is_respected():
    # the free choice would leave the window (-3 steps from 0.32); the dear one stays in it
    steps = [_opts((0.0, -3), (4.0, 0)), _opts((0.0, 0))]
    sol = solve(steps, 0.32, SocGrid(0.3, 0.7, 41))
    assert sol.fuel_j == pytest.approx(4.0)
    assert sol.soc.min() >= 0.3


def test_no_feasible_sequence_is_an_error():
    with pytest.raises(ValueError, match="no sequence"):
        solve([_opts((0.0, -3))], 0.5, SocGrid(0.3, 0.7, 41))


@pytest.mark.parametrize("kwargs", [dict(lo=0.7, hi=0.3), dict(lo=-0.1, hi=0.5), dict(lo=0.2, hi=0.5, points=2)])
def test_bad_grid_is_an_error(kwargs):
    with pytest.raises(ValueError, match="SOC grid"):
        SocGrid(**kwargs)


def test_start_outside_the_grid_is_an_error():
    with pytest.raises(ValueError, match="outside"):
        solve([_opts((0.0, 0))], 0.9, SocGrid(0.3, 0.7, 41))


def test_options_need_equal_lengths():
    with pytest.raises(ValueError, match="same length"):
        Options(np.zeros(2), np.zeros(1), np.zeros(2))
