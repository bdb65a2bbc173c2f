"""Vehicle catalogs, found through the entry-point group ``powertrain_hil.vehicles``.

A catalog (ours is ``ecus.vehicles:catalog``) offers ``names()`` and
``load(name, overrides) -> Vehicle``. ``hil`` never imports ``ecus``: it asks
the installed catalogs, lazily, like python-can finds its interfaces.
A catalog reports bad vehicle data by raising ``ValueError`` with a message
that names the file and key.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from functools import cache
from importlib.metadata import entry_points
from typing import Any, Protocol

import numpy as np

from hil.ecu import Ecu
from hil.errors import HilError

GROUP = "powertrain_hil.vehicles"


class Vehicle(Protocol):
    name: str

    def build_ecus(self, cycle) -> Sequence[Ecu]:
        """The ECUs of this vehicle for one run over ``cycle``."""

    def metrics(self, history: Mapping[str, np.ndarray], cycle) -> tuple[dict[str, Any], int]:
        """``(metrics, trace_misses)`` of a finished run."""

    def table(self, run: Callable[..., Any], load_cycle: Callable[[str], Any]) -> dict[str, Any]:
        """The study's table for this vehicle, shaped like its targets.yaml entry."""

    def plot(self, result, out_path) -> None:
        """Draw a finished run (a ``RunResult``) as a PNG at ``out_path``; ``hil plot`` calls it.

        Optional: ``hil plot`` reports a vehicle without it as an error. Needs matplotlib.
        """


@cache
def catalogs() -> tuple:
    found = []
    for ep in sorted(entry_points(group=GROUP), key=lambda e: e.name):
        try:
            found.append(ep.load())
        except Exception as exc:  # a broken plug-in must not take the bench down
            raise HilError(f"vehicle catalog {ep.name!r} ({ep.value}) failed to load: {exc}") from exc
    if not found:
        raise HilError(f"no vehicle catalog installed (entry-point group {GROUP}); "
                       "install the project with `pip install -e .`")
    return tuple(found)


def vehicle_names() -> list[str]:
    return sorted(n for c in catalogs() for n in c.names())


def load_vehicle(name: str, overrides: Mapping[str, object] | None = None) -> Vehicle:
    for catalog in catalogs():
        if name in catalog.names():
            try:
                return catalog.load(name, dict(overrides or {}))
            except ValueError as exc:
                raise HilError(str(exc)) from None
    raise HilError(f"unknown vehicle {name!r}: expected one of {', '.join(vehicle_names())}")
