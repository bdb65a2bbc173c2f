"""Linear interpolation of one scalar in a table, without numpy's per-call overhead.

``np.interp`` on a single float spends most of its time converting its arguments; a model that
looks up one value a tick (the minimum-BSFC line, a road grade) pays that 137 000 times a UDDS.
:class:`Table1D` gives the same value bit for bit (the same clamping at the ends, the node's own
value at a node, and numpy's ``slope * (x - x_j) + y_j`` in between), for finite tables.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Sequence


class Table1D:
    """``y(x)`` by linear interpolation over increasing ``xs``, held at the end values outside them."""

    __slots__ = ("xs", "ys", "_last")

    def __init__(self, xs: Sequence[float], ys: Sequence[float]) -> None:
        if len(xs) != len(ys) or not len(xs):
            raise ValueError("a table needs as many y as x values, at least one")
        self.xs = tuple(float(x) for x in xs)
        self.ys = tuple(float(y) for y in ys)
        self._last = len(self.xs) - 1

    def __call__(self, x: float) -> float:
        xs, ys = self.xs, self.ys
        j = bisect_right(xs, x) - 1
        if j < 0:
            return ys[0]
        if j >= self._last:
            return ys[-1]
        x_j = xs[j]
        if x == x_j:
            return ys[j]
        y_j = ys[j]
        return (ys[j + 1] - y_j) / (xs[j + 1] - x_j) * (x - x_j) + y_j
