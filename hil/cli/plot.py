"""``hil plot NAME --cycle C --out FILE.png``: one lockstep run, drawn by the vehicle's ``plot``;
``hil plot TRACE --signals A+B,C --out FILE.png``: signals of a recorded trace over time (A and B
overlaid in one panel, C below; time from the trace's first frame; value-table and integer signals as
steps, value tables with their names)."""

from __future__ import annotations

import sys
from importlib.util import find_spec
from pathlib import Path

from hil.cli.common import add_vehicle_options, load, print_json, progress_factory, warn_backsteps
from hil.cycles import load_cycle
from hil.errors import HilError
from hil.network import Network
from hil.runtime.runner import Bench, run_lockstep
from hil.traces import open_reader
from hil.traces.plot import collect, panels, plot_series, resolve
from hil.vehicles import j1711_plotter, run_plotter


def add_subparser(sub) -> None:
    p = sub.add_parser("plot", help="plot a run of a vehicle over a cycle, or signals of a trace (needs matplotlib)")
    add_vehicle_options(p)
    p.add_argument("--cycle", default=None, metavar="C", help="udds, hwfet, us06 or a CSV path (a vehicle run)")
    p.add_argument("--signals", default=None, metavar="A+B,C",
                   help="NAME is a trace: plot these signals (Signal or Message.Signal) over time; a comma "
                        "between panels, + overlays signals in one panel (e.g. TargetSpeed+VehicleSpeed)")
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
    if args.signals is not None and args.cycle is not None:
        raise HilError("give --cycle (plot a run of vehicle NAME) or --signals (plot trace NAME), not both")
    if args.signals is not None:
        return _plot_trace(args, out)
    if args.cycle is None and not Path(args.name).suffix:
        vehicle, network = load(args)
        sequence = j1711_plotter(vehicle)
        if sequence is not None:  # a plug-in: the charge-depleting + charge-sustaining sequence
            sequence(Bench(vehicle, network, progress_factory()), out)
            print(f"{vehicle.name}: charge-depleting sequence; wrote {out}")
            return 0
    if args.cycle is None:
        raise HilError("hil plot NAME needs --cycle C (a vehicle run) or --signals A,B (NAME is a trace)")
    vehicle, network = load(args)
    plot = run_plotter(vehicle)
    if plot is None:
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


def _plot_trace(args, out: Path) -> int:
    network = Network.from_file(args.dbc)
    groups = panels(args.signals)
    names = [n for g in groups for n in g]
    if not names:
        raise HilError("--signals: expected one or more signal names: comma between panels, + to overlay")
    resolved = [resolve(network, g) for g in groups]
    wanted = list(dict.fromkeys(key for g in resolved for key in g))
    reader = open_reader(args.name)
    series, decoder, start_s = collect(reader, network, wanted)
    warn_backsteps(reader)
    empty = [f"{m}.{s}" for (m, s), (t, _) in series.items() if not t]
    if empty:
        raise HilError(f"{args.name}: no frames of {', '.join(empty)} in the trace")
    try:
        plot_series(series, network, f"{Path(args.name).name}: {args.signals}", out, resolved, start_s)
    except OSError as exc:
        raise HilError(f"--out {out}: cannot write: {exc}") from None
    warning = decoder.stats.unknown_warning()
    if warning:
        print(f"hil: warning: {warning}", file=sys.stderr)
    print(f"{args.name}: {len(series)} signals, {decoder.stats.frames} frames; wrote {out}")
    return 0
