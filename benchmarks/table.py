"""Benchmark: wall time of a full ``hil table NAME`` (default conv-100kw), in-process.

Does what ``hil/cli/table.py`` does, minus the printing: ``load_vehicle(name)``,
``Network.from_file(DBC_DEFAULT)``, then ``hil.study.tables.vehicle_table(vehicle, network)``
(for a conventional car: UDDS, HWFET and US06 in lockstep plus the 40 s
acceleration run and the performance figures). ``perf_counter`` around the whole
of it, vehicle loading included. The last line is one JSON object.

    .venv/bin/python benchmarks/table.py [--vehicle NAME] [--runs N]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from collections.abc import Sequence

from hil.errors import HilError
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.study.tables import vehicle_table
from hil.vehicles import load_vehicle

DEFAULT_VEHICLE = "conv-100kw"


def table_once(name: str) -> tuple[float, dict]:
    """Wall seconds of one in-process ``hil table NAME`` and the table itself."""
    start = time.perf_counter()
    vehicle = load_vehicle(name)
    table = vehicle_table(vehicle, Network.from_file(DBC_DEFAULT)).table
    return time.perf_counter() - start, table


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", default=DEFAULT_VEHICLE, metavar="NAME",
                        help=f"vehicle (see `hil list`; default {DEFAULT_VEHICLE})")
    parser.add_argument("--runs", type=int, default=1, help="timed runs (the median is kept; default 1)")
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    try:
        load_vehicle(args.vehicle)
    except HilError as exc:
        parser.error(str(exc))
    print(f"hil table {args.vehicle}, in-process, {args.runs} run(s)", flush=True)
    walls = []
    for i in range(args.runs):
        wall, table = table_once(args.vehicle)
        walls.append(wall)
        print(f"  run {i + 1}/{args.runs}: {wall:.2f} s ({', '.join(table)})", flush=True)
    wall = statistics.median(walls)
    print(f"table wall {wall:.2f} s" + (f" (median; {min(walls):.2f}-{max(walls):.2f} s)" if args.runs > 1 else ""))
    print(json.dumps({"vehicle": args.vehicle, "table_wall_s": round(wall, 2), "runs": args.runs,
                      "python": platform.python_version(), "machine": platform.machine()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
