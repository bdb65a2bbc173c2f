"""Benchmark: lockstep CPU time of this checkout against another commit, alternating, on a shared machine.

    .venv/bin/python benchmarks/ab_commits.py REV [--vehicle glider --vehicle conv-100kw] [--pairs 4] [--no-bus]

REV is checked out into a temporary worktree; each measurement is a fresh process that imports
either tree (``PYTHONPATH``) and times one ``run_lockstep(vehicle, udds, network)`` in CPU seconds
(``time.process_time``, so a loaded machine inflates neither side much); ``--no-bus``: one
``run_direct`` instead. The two trees alternate,
A then B, ``--pairs`` times; the result is the median of each and their ratio (this / REV). The last
line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MEASURE = """
import sys, time
try:
    from hil.runtime.runner import run_direct, run_lockstep
except ImportError:  # trees before the runtime/ layout
    from hil.runner import run_direct, run_lockstep
from hil.cycles import load_cycle
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.vehicles import load_vehicle
vehicle, cycle, network = load_vehicle(sys.argv[1]), load_cycle("udds"), Network.from_file(DBC_DEFAULT)
start = time.process_time()
(run_direct if sys.argv[2] == "direct" else run_lockstep)(vehicle, cycle, network)
print(time.process_time() - start)
"""


def cpu_s(tree: Path, vehicle: str, path: str = "lockstep") -> float:
    out = subprocess.run([sys.executable, "-c", MEASURE, vehicle, path], env={"PYTHONPATH": str(tree), "PATH": ""},
                         cwd=tree, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", help="the commit to compare with")
    parser.add_argument("--vehicle", action="append", help="repeatable (default: glider, conv-100kw)")
    parser.add_argument("--pairs", type=int, default=4)
    parser.add_argument("--no-bus", action="store_true", help="time the direct path (run_direct)")
    args = parser.parse_args()
    results = {}
    path = "direct" if args.no_bus else "lockstep"
    with tempfile.TemporaryDirectory(prefix="ab-") as tmp:
        other = Path(tmp) / "tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(other), args.rev],
                       check=True, capture_output=True)
        try:
            for vehicle in args.vehicle or ["glider", "conv-100kw"]:
                this, that = [], []
                for _ in range(args.pairs):
                    this.append(cpu_s(ROOT, vehicle, path))
                    that.append(cpu_s(other, vehicle, path))
                    print(f"{vehicle}: this {this[-1]:.2f} s, {args.rev} {that[-1]:.2f} s CPU", flush=True)
                a, b = statistics.median(this), statistics.median(that)
                results[vehicle] = {"this_cpu_s": round(a, 3), "rev_cpu_s": round(b, 3), "ratio": round(a / b, 3)}
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(other)], check=True)
    print(json.dumps({"rev": args.rev, "pairs": args.pairs, "path": path,
                      "results": results}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
