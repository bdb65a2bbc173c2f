"""A vehicle's study table, computed on the bench: the one way ``hil table``, ``hil targets``,
``hil validate`` (tables and variants) and ``hil sweep --table`` compute it.

:func:`vehicle_table` hands the vehicle's table procedure a :class:`TableBench` and returns the table
with that bench, which keeps every run of a named cycle the procedure asked for (the forward runs of
validation, the trace misses of a sweep point). :func:`compute_table` does the same from a vehicle's
name in a fresh process (picklable, for worker pools).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from hil.cycles import Cycle
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.results import RunResult
from hil.runtime.runner import Bench
from hil.vehicles import Table, Vehicle, load_vehicle

ProgressFactory = Callable[[str, float], Callable[[float], None] | None]


class TableBench(Bench):
    """The bench of one table: ``named_runs`` holds the run of each named cycle it was asked for, in the
    order first asked (a named cycle runs once: the bench keeps it)."""

    def __init__(self, vehicle: Vehicle, network: Network | None = None,
                 progress_factory: ProgressFactory | None = None, bus: bool = True) -> None:
        super().__init__(vehicle, network, progress_factory, bus=bus)
        self.named_runs: dict[str, RunResult] = {}

    def run(self, cycle: str | Cycle) -> RunResult:
        result = super().run(cycle)
        if isinstance(cycle, str):
            self.named_runs.setdefault(cycle, result)
        return result


@dataclass(frozen=True)
class TableRun:
    """A computed table and the bench that ran it."""

    table: Table
    bench: TableBench


def vehicle_table(vehicle: Vehicle, network: Network | None = None, *, bus: bool = True,
                  progress_factory: ProgressFactory | None = None,
                  bench_type: Callable[..., TableBench] | None = None) -> TableRun:
    """``vehicle``'s study table on a fresh bench (lockstep over CAN; ``bus=False``: the direct path);
    ``bench_type``: makes the bench in :class:`TableBench`'s place (one that records its runs:
    ``hil.study.work``)."""
    bench = (bench_type or TableBench)(vehicle, network, progress_factory, bus=bus)
    return TableRun(vehicle.table(bench), bench)


def compute_table(name: str, overrides: Mapping[str, object] | None = None, bus: bool = True,
                  dbc: str | Path = DBC_DEFAULT, progress_factory: ProgressFactory | None = None,
                  bench_type: Callable[..., TableBench] | None = None) -> Table:
    """``hil table NAME --json`` of one vehicle, loaded here (picklable, for worker processes)."""
    vehicle = load_vehicle(name, overrides)
    return vehicle_table(vehicle, Network.from_file(dbc), bus=bus, progress_factory=progress_factory,
                         bench_type=bench_type).table
