"""Sweeps: the cartesian product of vehicle-file variations, every point a full lockstep run over CAN.

A point is one set of ``--set`` overrides. ``run_point`` runs it from
scratch (vehicle, network, bench) so it can run in any process or on any
dask worker, and returns a plain, picklable record. A failure of any kind
(a bad value, an exception, a trace-miss storm) is a record with an error,
never an exception that stops the sweep.
"""

from __future__ import annotations

import itertools
import time
import traceback
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from hil.errors import HilError
from hil.network import Network
from hil.overrides import load_yaml, parse_overrides
from hil.results import RunResult
from hil.runtime.runner import Bench, run_direct, run_lockstep
from hil.study.tables import vehicle_table

#: a run whose samples are more than this share off the trace (> 2 mph) is a failed point
TRACE_MISS_STORM = 0.10


@dataclass(frozen=True)
class Point:
    """One point of a sweep: its place in the product and its overrides."""

    index: int
    overrides: tuple[tuple[str, Any], ...]

    @property
    def key(self) -> str:
        """Stable identity of the point (what ``--resume`` matches on): ``a.b=1,c.d=x``."""
        return ",".join(f"{k}={v!r}" for k, v in self.overrides)


@dataclass(frozen=True)
class Job:
    """What every point runs: a vehicle over one cycle (``cycle``) or its whole table (``cycle=None``)."""

    vehicle: str
    cycle: str | None = None
    dbc: str = ""
    fixed: tuple[tuple[str, Any], ...] = field(default=())  # overrides common to every point
    bus: bool = True  # False: the direct path (--no-bus)


def parse_vary(items: Sequence[str]) -> dict[str, list]:
    """``["engine.scale=0.84,1.0"] -> {"engine.scale": [0.84, 1.0]}`` (values are YAML scalars)."""
    vary: dict[str, list] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        values = [v.strip() for v in raw.split(",")]
        if not sep or not key.strip() or not all(values):
            raise HilError(f"--vary {item!r}: expected key.path=v1,v2,...")
        if key.strip() in vary:
            raise HilError(f"--vary {key.strip()}: given twice")
        vary[key.strip()] = [parse_overrides([f"{key}={v}"])[key.strip()] for v in values]
    return vary


def load_sweep_file(path: str | Path) -> dict[str, Any]:
    """A sweep file: ``vary: {key.path: [v1, v2]}`` and optionally ``vehicle``, ``cycle``, ``set``."""
    try:
        spec = load_yaml(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise HilError(f"{path}: cannot read the sweep file: {exc}") from None
    if not isinstance(spec, dict) or not isinstance(spec.get("vary"), dict) or not spec["vary"]:
        raise HilError(f"{path}: expected a mapping with 'vary: {{key.path: [values]}}'")
    unknown = set(spec) - {"vehicle", "cycle", "table", "vary", "set"}
    if unknown:
        raise HilError(f"{path}: unknown key(s) {', '.join(sorted(unknown))} (expected vehicle, cycle, table, vary, set)")
    for key, values in spec["vary"].items():
        if not isinstance(values, list) or not values:
            raise HilError(f"{path}: vary.{key}: expected a non-empty list of values")
    return spec


def expand(vary: Mapping[str, Sequence[Any]]) -> list[Point]:
    """The cartesian product, the first key varying slowest."""
    keys = list(vary)
    return [Point(i, tuple(zip(keys, combo))) for i, combo in enumerate(itertools.product(*vary.values()))]


def _misses(result: RunResult) -> tuple[int, int]:
    """``(trace misses, samples)`` of a run."""
    return result.trace_misses, len(next(iter(result.history.values()), ()))


def run_point(job: Job, point: Point) -> dict[str, Any]:
    """Run one point from scratch; the record says ``ok`` with its results or ``error`` with why."""
    from hil.vehicles import load_vehicle

    record: dict[str, Any] = {"index": point.index, "key": point.key, "overrides": dict(point.overrides)}
    start = time.perf_counter()
    try:
        vehicle = load_vehicle(job.vehicle, {**dict(job.fixed), **dict(point.overrides)})
        network = Network.from_file(job.dbc)
        if job.cycle is None:
            done = vehicle_table(vehicle, network, bus=job.bus)
            results = done.table
            misses = {c: _misses(r) for c, r in done.bench.named_runs.items()}
        else:
            run = (run_lockstep if job.bus else run_direct)(vehicle, Bench(vehicle, network).cycle(job.cycle), network)
            results = dict(run.metrics)
            misses = {job.cycle: _misses(run)}
        record["trace_misses"] = {c: m for c, (m, _) in misses.items()}
        storms = [f"{c}: {m} of {n} samples" for c, (m, n) in misses.items() if n and m > TRACE_MISS_STORM * n]
        if storms:
            raise HilError(f"trace-miss storm (more than {TRACE_MISS_STORM:.0%} of the samples > 2 mph off "
                           f"the trace): {'; '.join(storms)}")
        record.update(status="ok", results=results)
    except HilError as exc:
        record.update(status="error", error=str(exc))
    except Exception as exc:  # any failure of one point is that point's result
        record.update(status="error", error=f"{type(exc).__name__}: {exc}",
                      traceback=traceback.format_exc(limit=8))
    record["wall_s"] = round(time.perf_counter() - start, 3)
    return record


def flatten(results: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested results as one row: ``{"udds": {"fuel_wh_per_km": x}} -> {"udds.fuel_wh_per_km": x}``."""
    row: dict[str, Any] = {}
    for key, value in results.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            row.update(flatten(value, name + "."))
        else:
            row[name] = value
    return row
