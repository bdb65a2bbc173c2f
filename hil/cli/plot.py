"""``hil plot NAME --cycle C --out FILE.png``: one lockstep run, drawn by the vehicle's ``plot``."""

from __future__ import annotations

from importlib.util import find_spec
from pathlib import Path

from hil.cli.common import add_vehicle_options, load, print_json, progress_factory
from hil.cycles import load_cycle
from hil.errors import HilError
from hil.runner import run_lockstep


def add_subparser(sub) -> None:
    p = sub.add_parser("plot", help="run a vehicle over a drive cycle and plot the run (needs matplotlib)")
    add_vehicle_options(p)
    p.add_argument("--cycle", required=True, metavar="C", help="udds, hwfet, us06 or a CSV path")
    p.add_argument("--out", required=True, metavar="FILE.png", help="PNG to write (its directory must exist)")
    p.set_defaults(func=_do_plot)


def check_out(path: str) -> Path:
    """The output path, if it can be a PNG we write: a ``.png`` in an existing directory."""
    out = Path(path)
    if out.suffix.lower() != ".png":
        got = f"suffix {out.suffix!r}" if out.suffix else "no suffix"
        raise HilError(f"--out {path}: expected a .png file, got {got}")
    if not out.parent.is_dir():
        raise HilError(f"--out {path}: directory {out.parent} does not exist")
    return out


def _do_plot(args) -> int:
    out = check_out(args.out)
    if find_spec("matplotlib") is None:
        raise HilError("hil plot needs matplotlib: pip install matplotlib (or powertrain-hil[all])")
    vehicle, network = load(args)
    plot = getattr(vehicle, "plot", None)
    if not callable(plot):
        raise HilError(f"vehicle {vehicle.name!r} ({type(vehicle).__name__}) has no plot method")
    cycle = load_cycle(args.cycle)
    progress = progress_factory()(f"{vehicle.name} {cycle.name}", cycle.duration_s)
    result = run_lockstep(vehicle, cycle, network, progress=progress)
    try:
        plot(result, out)
    except OSError as exc:
        raise HilError(f"--out {out}: cannot write: {exc}") from None
    if args.json:
        print_json(result.to_json())
    else:
        print(f"{result.vehicle} on {result.cycle}: trace misses {result.trace_misses}; wrote {out}")
    return 0
