"""Sweep scaling: the same sweep with ``--workers 1`` and ``--workers 2`` (local process pool).

Each point is a full lockstep run of conv-100kw over the HWFET (one ``engine.scale`` each).
Every configuration runs ``--runs`` times, alternating, in fresh output directories; the
speed-up is median(wall, 1 worker) / median(wall, 2 workers), measured in this one process.

Usage: .venv/bin/python benchmarks/sweep.py [--points 8] [--runs 3] [--cycle hwfet]
Prints readable lines, then one JSON line.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time


def sweep_wall_s(points: int, workers: int, cycle: str, out: str) -> float:
    scales = ",".join(f"{0.8 + 0.4 * i / max(points - 1, 1):.3f}" for i in range(points))
    cmd = [sys.executable, "-m", "hil.cli", "sweep", "conv-100kw", "--vary", f"engine.scale={scales}",
           "--cycle", cycle, "--workers", str(workers), "--out", out]
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=8)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--cycle", default="hwfet")
    args = parser.parse_args()
    walls: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        for run in range(args.runs):
            for workers in (1, 2):
                wall = sweep_wall_s(args.points, workers, args.cycle, f"{tmp}/w{workers}-{run}")
                walls[workers].append(wall)
                print(f"run {run + 1}, --workers {workers}: {wall:.2f} s", flush=True)
    med = {w: statistics.median(v) for w, v in walls.items()}
    speedup = med[1] / med[2]
    print(f"median: 1 worker {med[1]:.2f} s, 2 workers {med[2]:.2f} s, speed-up {speedup:.2f}x")
    print(json.dumps({"date": time.strftime("%Y-%m-%d"), "points": args.points, "cycle": args.cycle,
                      "runs": args.runs, "wall_s": walls, "median_s": med, "speedup": round(speedup, 3),
                      "cpus": os.cpu_count(), "python": platform.python_version()}))


if __name__ == "__main__":
    main()
