"""Benchmark: the CPU a ``hil`` command's process takes to start, with python-can imported through
hil.mf4_import (asammdf held back, as ``hil`` does) against python-can imported first (asammdf and
pandas with it, as before).

    .venv/bin/python benchmarks/startup.py [--pairs 7] [--command list]

Each measurement is a fresh interpreter that runs ``hil COMMAND`` in-process (``hil.cli.main``); the
two sides alternate, ``--pairs`` times, and their CPU (user + system, from the child's rusage) is
compared by medians. The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIDES = {"held_back": "from hil.cli import main\nmain({argv})",
         "can_first": "import can\nfrom hil.cli import main\nmain({argv})"}


def child_cpu_s(code: str) -> float:
    """CPU seconds of one fresh interpreter running ``code`` (its output discarded)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=7)
    ap.add_argument("--command", default="list", help="the hil command line (default: list)")
    args = ap.parse_args()
    argv = repr(args.command.split())
    cpu = {side: [] for side in SIDES}
    for _ in range(args.pairs):
        for side, code in SIDES.items():
            cpu[side].append(child_cpu_s(code.format(argv=argv)))
    medians = {side: statistics.median(v) for side, v in cpu.items()}
    for side, v in cpu.items():
        print(f"{side}: median {medians[side]:.3f} s CPU ({', '.join(f'{x:.3f}' for x in v)})")
    print(json.dumps({"command": args.command, "pairs": args.pairs, "held_back_cpu_s": medians["held_back"],
                      "can_first_cpu_s": medians["can_first"],
                      "ratio": medians["held_back"] / medians["can_first"],
                      "python": platform.python_version(), "machine": platform.machine(),
                      "cpus": os.cpu_count()}))


if __name__ == "__main__":
    main()
