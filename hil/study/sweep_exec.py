"""Where sweep points run (in this process, a local process pool, a dask cluster) and where they land.

Results land point by point in ``DIR/points.jsonl``: one JSON line per
finished point, flushed and fsynced before the next, so a killed sweep loses
only the points in flight and ``--resume`` skips what is on disk. The table
files (``results.csv``, ``results.json``) are rewritten from those lines at
the end. ``dask://HOST:PORT`` submits to an existing dask.distributed
scheduler; its workers need this project installed.
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from hil.errors import HilError
from hil.study.pool import spawn_pool
from hil.study.sweep import Job, Point, flatten, run_point

POINTS_FILE = "points.jsonl"
SPEC_FILE = "sweep.json"
Record = dict[str, Any]


class SweepStore:
    """The sweep's directory: its spec, the finished points, the table."""

    def __init__(self, out_dir: str | Path, spec: dict[str, Any], resume: bool) -> None:
        self.dir = Path(out_dir)
        self.points_path = self.dir / POINTS_FILE
        spec_path = self.dir / SPEC_FILE
        if resume:
            if not spec_path.exists():
                raise HilError(f"--resume: {self.dir} holds no sweep ({SPEC_FILE} missing)")
            if json.loads(spec_path.read_text()) != spec:
                raise HilError(f"--resume: {self.dir} holds a different sweep (compare {spec_path})")
        elif self.points_path.exists() and self.points_path.stat().st_size:
            raise HilError(f"{self.dir} already holds sweep results: pass --resume, or another --out")
        self.dir.mkdir(parents=True, exist_ok=True)
        spec_path.write_text(json.dumps(spec, indent=2) + "\n")
        self.done: dict[str, Record] = self._read() if resume else {}
        self._file = open(self.points_path, "a" if resume else "w", encoding="utf-8")

    def _read(self) -> dict[str, Record]:
        done: dict[str, Record] = {}
        if not self.points_path.exists():
            return done
        lines = self.points_path.read_text(encoding="utf-8").splitlines()
        for line in lines:
            try:
                record = json.loads(line)
            except json.JSONDecodeError:  # a line cut by a kill: that point runs again
                continue
            done[record["key"]] = record
        # drop a torn last line so appends start on a fresh line
        self.points_path.write_text("".join(json.dumps(r) + "\n" for r in done.values()), encoding="utf-8")
        return done

    def add(self, record: Record) -> None:
        self._file.write(json.dumps(record, allow_nan=True) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.done[record["key"]] = record

    def close(self) -> None:
        self._file.close()

    def write_table(self, points: Sequence[Point]) -> list[Record]:
        """``results.json`` (the records in point order) and ``results.csv`` (one flattened row each)."""
        records = [self.done[p.key] for p in points if p.key in self.done]
        (self.dir / "results.json").write_text(json.dumps(records, indent=2, allow_nan=True) + "\n")
        rows = [{"index": r["index"], **{f"set.{k}": v for k, v in r["overrides"].items()}, "status": r["status"],
                 "error": r.get("error", ""), "wall_s": r["wall_s"], **flatten(r.get("results", {}))}
                for r in records]
        columns = list(dict.fromkeys(c for row in rows for c in row))
        with open(self.dir / "results.csv", "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, columns)
            writer.writeheader()
            writer.writerows(rows)
        return records


def _run(args: tuple[Job, Point]) -> Record:
    return run_point(*args)


def _local(job: Job, points: Sequence[Point], workers: int) -> Iterator[Record]:
    for point in points:
        yield run_point(job, point)


def _processes(job: Job, points: Sequence[Point], workers: int) -> Iterator[Record]:
    pool = spawn_pool(workers)
    try:
        yield from pool.imap_unordered(_run, [(job, p) for p in points])
        pool.close()
    finally:
        pool.terminate()  # a stopped sweep (SIGTERM, Ctrl-C) does not wait for the points in flight
        pool.join()


def _dask(scheduler: str) -> Callable[[Job, Sequence[Point], int], Iterator[Record]]:
    def run(job: Job, points: Sequence[Point], workers: int) -> Iterator[Record]:
        try:
            from distributed import Client, as_completed
        except ImportError:
            raise HilError("--scheduler dask://...: dask.distributed is not installed "
                           "(pip install 'powertrain-hil[all]')") from None
        try:
            client = Client("tcp://" + scheduler[len("dask://"):], timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise HilError(f"--scheduler {scheduler}: cannot reach the scheduler: {exc}") from None
        try:
            futures = client.map(run_point, [job] * len(points), list(points), pure=False)
            for future in as_completed(futures):
                yield future.result()
        finally:
            client.close()
    return run


def executor(scheduler: str) -> Callable[[Job, Sequence[Point], int], Iterator[Record]]:
    """``local`` (this process, in order), ``processes`` (a pool of ``workers``) or ``dask://HOST:PORT``."""
    if scheduler == "local":
        return _local
    if scheduler == "processes":
        return _processes
    if scheduler.startswith("dask://") and len(scheduler) > len("dask://"):
        return _dask(scheduler)
    raise HilError(f"--scheduler {scheduler!r}: expected local, processes or dask://HOST:PORT")
