"""``hil sweep NAME --vary key.path=v1,v2 ...``: every combination, each a full lockstep run over CAN."""

from __future__ import annotations

import os
import signal
import sys
from contextlib import contextmanager

from hil.cli.common import print_json
from hil.errors import HilError
from hil.overrides import parse_overrides
from hil.paths import DBC_DEFAULT
from hil.study.sweep import Job, expand, flatten, load_sweep_file, parse_vary
from hil.study.sweep_exec import SweepStore, executor
from hil.vehicles import load_vehicle

EXIT_POINTS_FAILED = 1


def add_subparser(sub) -> None:
    p = sub.add_parser("sweep", help="run a vehicle over the cartesian product of parameter variations")
    p.add_argument("name", metavar="NAME", nargs="?", help="vehicle name (or `vehicle:` in --from-file)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY.PATH=V1,V2,...",
                   help="values of one vehicle-file key (repeatable: the product of all)")
    p.add_argument("--from-file", metavar="SWEEP.yaml", help="vehicle, cycle, vary and set from a YAML file")
    what = p.add_mutually_exclusive_group()
    what.add_argument("--cycle", metavar="C", help="one run per point over this cycle")
    what.add_argument("--table", action="store_true", help="the vehicle's whole table per point (default)")
    p.add_argument("--set", dest="overrides", action="append", metavar="KEY.PATH=VALUE",
                   help="an override common to every point (repeatable)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, metavar="N",
                   help="points at once (default: all cores)")
    p.add_argument("--scheduler", default="processes", metavar="local|processes|dask://HOST:PORT",
                   help="where points run (default: a local process pool)")
    p.add_argument("--out", metavar="DIR", help="results directory (default: sweep-NAME)")
    p.add_argument("--resume", action="store_true", help="skip the points already in DIR")
    p.add_argument("--no-bus", action="store_true", help="every point on the direct path (no frames; fast)")
    p.add_argument("--dbc", default=str(DBC_DEFAULT), metavar="FILE", help="network definition")
    p.add_argument("--json", action="store_true", help="print every point's record as JSON")
    p.set_defaults(func=_do_sweep)


def _spec(args) -> dict:
    spec = load_sweep_file(args.from_file) if args.from_file else {}
    name = args.name or spec.get("vehicle")
    if not name:
        raise HilError("sweep: name a vehicle (NAME or `vehicle:` in --from-file)")
    vary = {**{k: list(v) for k, v in spec.get("vary", {}).items()}, **parse_vary(args.vary)}
    if not vary:
        raise HilError("sweep: nothing varies: give --vary key.path=v1,v2,... or --from-file")
    if args.workers < 1:
        raise HilError(f"--workers {args.workers}: expected at least 1")
    fixed = {**spec.get("set", {}), **parse_overrides(args.overrides)}
    cycle = args.cycle or (None if args.table or spec.get("table") else spec.get("cycle"))
    load_vehicle(name, fixed)  # the vehicle and the common overrides are checked before any point runs
    return {"vehicle": name, "cycle": cycle, "vary": vary, "set": fixed, "dbc": str(args.dbc), "bus": not args.no_bus}


@contextmanager
def _sigterm_stops():
    """SIGTERM stops the sweep like Ctrl-C: finished points are on disk, the ones in flight are dropped."""
    def stop(signum, frame):
        raise KeyboardInterrupt
    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _progress(total: int, done: int, label: str):
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=total, initial=done, desc=label, unit="point", file=sys.stderr)


def _do_sweep(args) -> int:
    with _sigterm_stops():
        return _sweep(args)


def _sweep(args) -> int:
    spec = _spec(args)
    points = expand(spec["vary"])
    job = Job(spec["vehicle"], spec["cycle"], spec["dbc"], tuple(spec["set"].items()), spec["bus"])
    run = executor(args.scheduler)
    store = SweepStore(args.out or f"sweep-{spec['vehicle']}", spec, args.resume)
    todo = [p for p in points if p.key not in store.done]
    bar = _progress(len(points), len(points) - len(todo), f"sweep {spec['vehicle']}")
    try:
        for record in run(job, todo, min(args.workers, max(len(todo), 1))):
            store.add(record)
            if bar is not None:
                bar.update(1)
    except KeyboardInterrupt:
        print(f"hil: sweep stopped: {len(store.done)} of {len(points)} points in {store.dir}; "
              f"--resume finishes it", file=sys.stderr)
        raise
    finally:
        if bar is not None:
            bar.close()
        store.close()
        records = store.write_table(points)
    failed = [r for r in records if r["status"] != "ok"]
    if args.json:
        print_json(records)
    else:
        _print_summary(records, store)
    for r in failed:
        print(f"hil: point {r['index']} ({r['key']}) failed: {r['error']}", file=sys.stderr)
    return EXIT_POINTS_FAILED if failed else 0


def _headline(row: dict) -> dict:
    keys = [k for k in row if k.endswith("_wh_per_km") and (k.startswith("combined.") or "." not in k)]
    keys += [k for k in ("performance.zero_to_60_s",) if k in row]
    return {k: row[k] for k in keys[:6]}


def _print_summary(records: list[dict], store: SweepStore) -> None:
    for r in records:
        head = _headline(flatten(r.get("results", {})))
        cells = "  ".join(f"{k}={v:.4g}" for k, v in head.items()) if r["status"] == "ok" else f"ERROR {r['error']}"
        print(f"{r['index']:>3}  {r['key']}  {cells}")
    print(f"{len(records)} points: {store.dir / 'results.csv'}, {store.dir / 'results.json'}")
