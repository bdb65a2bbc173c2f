"""Real-time replay benchmark: a 120 s trace played into the HVSC at speed 1.0.

Records the first ``--seconds`` (120) of conv-100kw on the UDDS in lockstep as a
BLF trace, then replays it ``--runs`` (3) times at ``--speed 1.0`` into a fresh
HVSC (``hil replay`` without the CLI). Per run: wall time from the first deadline
to the last frame, and the timing error of every played frame against its
recorded time (p50, p99, max); the medians over the runs are the figures.
Target: wall = seconds ± 0.5 s, p99 ≤ 1 ms. Prints a JSON line last.

Usage: .venv/bin/python benchmarks/replay.py [--seconds 120] [--runs 3]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
from pathlib import Path

from hil.cycles import load_cycle, truncate
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.runner import run_lockstep
from hil.traces import open_reader
from hil.traces.compare import compare, first_divergence, percentiles_ms
from hil.traces.replay import replay, split_trace
from hil.vehicles import load_vehicle


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--speed", type=float, default=1.0)
    args = ap.parse_args()
    network = Network.from_file(DBC_DEFAULT)
    cycle = truncate(load_cycle("udds"), args.seconds)
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        trace = Path(tmp) / "udds.blf"
        run_lockstep(load_vehicle("conv-100kw"), cycle, network, [trace])
        split = split_trace(list(open_reader(trace)), network, "HVSC")
    for k in range(args.runs):
        ecu = next(e for e in load_vehicle("conv-100kw").build_ecus(cycle) if e.node == "HVSC")
        run = replay(ecu, network, split, args.speed)
        diverged = first_divergence(compare(network, split.reference, run.outputs))
        errors = percentiles_ms(run.frame_errors_ns)
        runs.append({"wall_s": round(run.wall_s, 3), **errors, "differences": diverged is not None,
                     "scheduler": run.scheduler})
        print(f"run {k + 1}: wall {run.wall_s:.3f} s for {run.duration_s:g} s of trace, {errors['frames']} frames, "
              f"error p50 {errors['p50_ms']} ms, p99 {errors['p99_ms']} ms, max {errors['max_ms']} ms, "
              f"{'DIVERGED' if diverged else 'no differences'} ({run.scheduler})", flush=True)
    med = {key: statistics.median(r[key] for r in runs) for key in ("wall_s", "p50_ms", "p99_ms", "max_ms")}
    print(json.dumps({"seconds": args.seconds, "speed": args.speed, "frames": runs[0]["frames"], **med,
                      "wall_error_s": round(med["wall_s"] - args.seconds / args.speed, 3), "runs": args.runs,
                      "differences": any(r["differences"] for r in runs),
                      "python": platform.python_version(), "machine": platform.machine()}))


if __name__ == "__main__":
    main()
