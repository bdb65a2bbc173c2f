"""``hil table NAME``: the study's results table for one vehicle."""

from __future__ import annotations

from collections.abc import Mapping

from hil.cli.common import add_vehicle_options, load, print_columns, print_json, print_mapping, progress_factory
from hil.study.tables import vehicle_table

CYCLE_SECTIONS = ("udds", "hwfet", "combined", "us06")


def add_subparser(sub) -> None:
    p = sub.add_parser("table", help="the study's results table for a vehicle")
    add_vehicle_options(p)
    p.add_argument("--no-bus", action="store_true", help="every run on the direct path (no frames; fast)")
    p.set_defaults(func=_do_table)


def _do_table(args) -> int:
    vehicle, network = load(args)
    table = vehicle_table(vehicle, network, bus=not args.no_bus, progress_factory=progress_factory()).table
    if args.json:
        print_json(table)
    else:
        print(vehicle.name)
        print_table(table)
    return 0


def _cycle_columns(section: Mapping) -> dict[str, Mapping]:
    return {k: section[k] for k in CYCLE_SECTIONS if isinstance(section.get(k), Mapping)}


def print_table(table: Mapping, indent: str = "") -> None:
    """A study table as text: the drive-cycle sections side by side, then every other
    section; a section of drive cycles (a plug-in's ``cs``/``cd``, ``fuel_bound``) as its own
    columns under its name."""
    cycles = _cycle_columns(table)
    if cycles:
        print_columns(cycles, indent)
    for key, value in table.items():
        if key in cycles:
            continue
        if isinstance(value, Mapping) and _cycle_columns(value):
            print(f"{indent}{key}:")
            print_table(value, indent + "  ")
        elif isinstance(value, Mapping):
            print_mapping(f"{key}:", value, indent)
        else:
            print(f"{indent}{key}: {value}")
