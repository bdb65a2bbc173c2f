"""``hil list``: the vehicles and cycles the bench knows."""

from __future__ import annotations

from hil.cycles import cycle_names
from hil.vehicles import vehicle_names


def add_subparser(sub) -> None:
    p = sub.add_parser("list", help="list vehicles and cycles")
    p.set_defaults(func=_do_list)


def _do_list(args) -> int:
    print("vehicles: " + " ".join(vehicle_names()))
    print("cycles:   " + " ".join(cycle_names()))
    return 0
