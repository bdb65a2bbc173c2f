"""What a vehicle offers the bench, and the catalogs that supply vehicles.

Vehicles come from catalogs found through the entry-point group ``powertrain_hil.vehicles``.
A catalog (ours is ``ecus.vehicles:catalog``) offers ``names()`` and
``load(name, overrides) -> Vehicle``. ``hil`` never imports ``ecus``: it asks
the installed catalogs, lazily, like python-can finds its interfaces.
A catalog reports bad vehicle data by raising ``ValueError`` with a message
that names the file and key.

The contract is typed. :class:`Vehicle` is what every vehicle offers (its ECUs, the metrics of a run,
its study table); its table procedure is handed a :class:`ProcedureBench` (``hil.runtime.runner.Bench``).
What only some vehicles offer is a runtime-checkable protocol of its own (:class:`HasPerformance`,
:class:`PlotsRun`, :class:`PlotsJ1711`, :class:`HasValidationVariants`, :class:`KeepsChargeBalancedRuns`),
read through the accessors below: no caller looks a method up by its name.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from functools import cache
from importlib.metadata import entry_points
from os import PathLike
from typing import Any, Protocol, runtime_checkable

import numpy as np

from hil.cycles import Cycle
from hil.ecu import Ecu
from hil.errors import HilError
from hil.results import RunResult

GROUP = "powertrain_hil.vehicles"

#: a study table, shaped like the vehicle's targets.yaml entry (what ``hil table NAME --json`` prints)
Table = dict[str, Any]


class ProcedureBench(Protocol):
    """What a vehicle's table (or performance) procedure may ask of the bench: cycles and runs.
    ``hil.runtime.runner.Bench`` is the bench's own."""

    def cycle(self, name: str) -> Cycle:
        """A shipped drive cycle by name."""

    def make_cycle(self, name: str, time_s, speed_m_per_s, grade=None) -> Cycle:
        """A synthetic cycle (performance tests); ``name`` may select a shift schedule."""

    def run(self, cycle: str | Cycle) -> RunResult:
        """A run of the bench's vehicle; runs of named cycles are done once and kept."""


@runtime_checkable
class Vehicle(Protocol):
    """What every vehicle offers the bench."""

    name: str

    def build_ecus(self, cycle: Cycle) -> Sequence[Ecu]:
        """The ECUs of this vehicle for one run over ``cycle``."""

    def metrics(self, history: Mapping[str, np.ndarray], cycle: Cycle) -> tuple[dict[str, Any], int]:
        """``(metrics, trace_misses)`` of a finished run."""

    def table(self, bench: ProcedureBench) -> Table:
        """The study's table for this vehicle, shaped like its targets.yaml entry (``hil.study.tables``
        computes it: call that, not this)."""


@runtime_checkable
class HasPerformance(Protocol):
    """A vehicle with a powertrain: its table's ``performance`` section (0–60 mph, top speed,
    gradeability). The glider has none."""

    def performance(self, bench: ProcedureBench) -> dict[str, float | None]:
        ...


@runtime_checkable
class PlotsRun(Protocol):
    """A vehicle that draws a finished run (``hil plot NAME --cycle C``; needs matplotlib)."""

    def plot(self, result: RunResult, out_path: str | PathLike[str]) -> None:
        """Draw ``result`` as a PNG at ``out_path``."""


@runtime_checkable
class PlotsJ1711(Protocol):
    """A plug-in: the J1711-style figure of its charge-depleting + charge-sustaining sequence
    (``hil plot NAME`` without ``--cycle``)."""

    def plot_j1711(self, bench: ProcedureBench, out_path: str | PathLike[str]) -> Any:
        """Run the sequence on ``bench`` and draw it as a PNG at ``out_path``."""


@runtime_checkable
class HasValidationVariants(Protocol):
    """A vehicle whose validation reports variants beside it (``hil validate``'s extra columns)."""

    def validation_variants(self) -> dict[str, dict[str, Any]]:
        """``{label: --set overrides}`` of each variant."""


@runtime_checkable
class KeepsChargeBalancedRuns(Protocol):
    """A hybrid whose table keeps its charge-balanced runs, by cycle (the forward runs of validation)."""

    cs_runs: Mapping[str, RunResult]


def run_plotter(vehicle: Vehicle) -> Callable[[RunResult, str | PathLike[str]], None] | None:
    """The vehicle's plot of a run, or None."""
    return vehicle.plot if isinstance(vehicle, PlotsRun) else None


def j1711_plotter(vehicle: Vehicle) -> Callable[[ProcedureBench, str | PathLike[str]], Any] | None:
    """The plug-in's J1711 figure, or None (not a plug-in)."""
    return vehicle.plot_j1711 if isinstance(vehicle, PlotsJ1711) else None


def validation_variants(vehicle: Vehicle) -> dict[str, dict[str, Any]]:
    """``{label: overrides}`` of the vehicle's validation variants; none for most vehicles."""
    return vehicle.validation_variants() if isinstance(vehicle, HasValidationVariants) else {}


def kept_runs(vehicle: Vehicle) -> Mapping[str, RunResult]:
    """The charge-balanced runs the vehicle's last table kept, by cycle; none for most vehicles."""
    return (vehicle.cs_runs or {}) if isinstance(vehicle, KeepsChargeBalancedRuns) else {}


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
