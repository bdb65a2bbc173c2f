"""``hil run NAME --cycle C``: one run of a vehicle on the lockstep bench."""

from __future__ import annotations

from hil.cli.common import add_vehicle_options, load, print_json, print_mapping, progress_factory
from hil.cycles import load_cycle
from hil.runner import run_lockstep


def add_subparser(sub) -> None:
    p = sub.add_parser("run", help="run a vehicle over a drive cycle")
    add_vehicle_options(p)
    p.add_argument("--cycle", required=True, metavar="C", help="udds, hwfet, us06 or a CSV path")
    p.add_argument("--log", action="append", default=[], metavar="FILE.log",
                   help="write every frame (candump format, virtual time); repeatable")
    p.set_defaults(func=_do_run)


def _do_run(args) -> int:
    vehicle, network = load(args)
    cycle = load_cycle(args.cycle)
    progress = progress_factory()(f"{vehicle.name} {cycle.name}", cycle.duration_s)
    result = run_lockstep(vehicle, cycle, network, args.log, progress)
    if args.json:
        print_json(result.to_json())
    else:
        print(f"{result.vehicle} on {result.cycle} ({result.mode}): trace misses {result.trace_misses}")
        print_mapping("metrics", result.metrics)
        print_mapping("timing", result.timing)
    return 0
