"""The work of ``hil validate``'s jobs in simulated seconds: what each job runs, and what for
(``tools/validate-work``). Simulated seconds do not depend on the machine's load.

A job runs as ``hil validate`` runs it (its ``validate_jobs``: a table over CAN and its
forward runs, or a variant's table on the direct path) on a :class:`WorkBench`, which records every
run with the purpose of the procedure that asked for it (:data:`PURPOSES`: ``cycle`` is the table's
own run of a named cycle; ``forward``: a run after the table). A run is ``repeated`` when the job
already ran the same cycle from the same start SOC on the same path.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from hil.cycles import Cycle
from hil.results import RunResult
from hil.study.tables import TableBench

#: the vehicle procedures whose runs (and CPU) are told apart, by method name → purpose
PURPOSES = {"table": "cycle", "charge_balanced_run": "cs", "charge_depleting_runs": "cd",
            "performance": "performance", "fuel_bound": "bound"}


@dataclass(frozen=True)
class RunWork:
    """One run of a job: its purpose, cycle, simulated seconds, path (``bus``), start SOC (None: the
    file's) and CPU seconds."""

    purpose: str
    cycle: str
    sim_s: float
    bus: bool
    soc_start: float | None
    cpu_s: float

    @property
    def key(self) -> tuple:
        return self.cycle, self.sim_s, self.bus, self.soc_start


@dataclass
class JobWork:
    """Every run of one job, and the CPU seconds of each purpose (runs and pure computations alike)."""

    runs: list[RunWork] = field(default_factory=list)
    cpu_s: dict[str, float] = field(default_factory=dict)

    def repeated(self) -> list[RunWork]:
        """The runs that repeat an earlier run of the job (same cycle, start SOC and path)."""
        seen: set[tuple] = set()
        out = []
        for r in self.runs:
            if r.key in seen:
                out.append(r)
            seen.add(r.key)
        return out

    def summary(self) -> dict[str, dict[str, float]]:
        """``{purpose: {runs, sim_s, cpu_s}}``, plus ``repeated`` and ``total``."""
        out: dict[str, dict[str, float]] = {}
        for r in self.runs:
            row = out.setdefault(r.purpose, {"runs": 0, "sim_s": 0.0, "cpu_s": 0.0})
            row["runs"] += 1
            row["sim_s"] += r.sim_s
        for purpose, cpu in self.cpu_s.items():
            out.setdefault(purpose, {"runs": 0, "sim_s": 0.0, "cpu_s": 0.0})["cpu_s"] = cpu
        again = self.repeated()
        out["repeated"] = {"runs": len(again), "sim_s": sum(r.sim_s for r in again),
                           "cpu_s": sum(r.cpu_s for r in again)}
        out["total"] = {k: sum(row[k] for p, row in out.items() if p != "repeated")
                        for k in ("runs", "sim_s", "cpu_s")}
        return out


class WorkBench(TableBench):
    """A table's bench that records each run it makes into ``work`` (see the module)."""

    def __init__(self, *args, work: JobWork | None = None, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.work = JobWork() if work is None else work
        self.purposes: list[str] = ["forward"]
        self._counted_s = 0.0   # CPU s counted to runs and purposes so far
        tag_procedures(self.vehicle, self)

    def run(self, cycle: str | Cycle) -> RunResult:
        if isinstance(cycle, str) and cycle in self._runs:
            return super().run(cycle)  # kept: no run
        start = time.process_time()
        result = super().run(cycle)
        cpu = time.process_time() - start
        self.cpu(self.purposes[-1], cpu)
        seconds = (cycle if isinstance(cycle, Cycle) else self.cycle(cycle)).duration_s
        soc = getattr(self.vehicle, "soc_start", None)  # a hybrid's procedure's start SOC
        self.work.runs.append(RunWork(self.purposes[-1], result.cycle, seconds, self.bus, soc, cpu))
        return result

    def cpu(self, purpose: str, seconds: float) -> None:
        self.work.cpu_s[purpose] = self.work.cpu_s.get(purpose, 0.0) + seconds
        self._counted_s += seconds

    @contextmanager
    def purpose(self, name: str) -> Iterator[None]:
        """Runs made inside the ``with`` are ``name``'s, and so is its CPU not counted to a run or to a
        purpose inside it."""
        self.purposes.append(name)
        start, counted = time.process_time(), self._counted_s
        try:
            yield
        finally:
            self.purposes.pop()
            self.cpu(name, time.process_time() - start - (self._counted_s - counted))


def tag_procedures(vehicle: Any, bench: WorkBench) -> None:
    """Wrap the vehicle's :data:`PURPOSES` procedures (those it has): their runs carry the purpose."""
    for method, purpose in PURPOSES.items():
        fn = getattr(vehicle, method, None)
        if callable(fn):
            setattr(vehicle, method, _tagged(fn, bench, purpose))


def _tagged(fn: Callable, bench: WorkBench, purpose: str) -> Callable:
    def tagged(*args, **kwargs):
        if bench.purposes[-1] == purpose:  # a procedure calling its own kind (a subclass's super())
            return fn(*args, **kwargs)
        with bench.purpose(purpose):
            return fn(*args, **kwargs)
    return tagged
