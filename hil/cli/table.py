"""``hil table NAME``: the study's results table for one vehicle."""

from __future__ import annotations

from collections.abc import Mapping

from hil.cli.common import add_vehicle_options, load, print_columns, print_json, print_mapping, progress_factory
from hil.runner import Bench

CYCLE_SECTIONS = ("udds", "hwfet", "combined", "us06")


def add_subparser(sub) -> None:
    p = sub.add_parser("table", help="the study's results table for a vehicle")
    add_vehicle_options(p)
    p.add_argument("--no-bus", action="store_true", help="every run on the direct path (no frames; fast)")
    p.set_defaults(func=_do_table)


def _do_table(args) -> int:
    vehicle, network = load(args)
    table = vehicle.table(Bench(vehicle, network, progress_factory(), bus=not args.no_bus))
    if args.json:
        print_json(table)
        return 0
    cycles = {k: table[k] for k in CYCLE_SECTIONS if k in table}
    print(vehicle.name)
    print_columns(cycles)
    for key, value in table.items():
        if key not in cycles:
            print_mapping(f"{key}:", value) if isinstance(value, Mapping) else print(f"{key}: {value}")
    return 0
