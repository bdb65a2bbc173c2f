"""``hil targets NAME... | --all [--from DIR] [--json]``: vehicles against the study's design targets.

Each vehicle's table is computed as by ``hil table`` (``hil.study.tables.compute_table``; several
vehicles in parallel worker processes) or read from ``DIR/NAME.json`` (``--from``; ``hil
validate`` saves every table in ``docs/results/``), then judged by
``hil.study.design_targets``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hil.study import design_targets
from hil.cli.common import print_json, progress_factory
from hil.errors import HilError
from hil.study.pool import worker_pool
from hil.network import Network
from hil.overrides import parse_overrides
from hil.paths import DBC_DEFAULT
from hil.study.tables import compute_table
from hil.vehicles import load_vehicle, vehicle_names


def add_subparser(sub) -> None:
    p = sub.add_parser("targets", help="vehicles against the design targets (met / not met, margin)")
    p.add_argument("names", nargs="*", metavar="NAME", help="vehicle name(s) (see `hil list`)")
    p.add_argument("--all", action="store_true", help="every shipped vehicle with a powertrain, side by side")
    p.add_argument("--from", dest="from_dir", metavar="DIR",
                   help="read the saved tables DIR/NAME.json (`hil validate` writes docs/results/) instead of running")
    p.add_argument("--set", dest="overrides", action="append", metavar="KEY.PATH=VALUE",
                   help="override a vehicle-file value (repeatable)")
    p.add_argument("--dbc", metavar="FILE", help="network definition (default: the project's)")
    p.add_argument("--no-bus", action="store_true", help="every run on the direct path (no frames; fast)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="vehicles run in parallel")
    p.add_argument("--json", action="store_true",
                   help="print {vehicle: {target: {value, limit, sense, met, margin, margin_pct, source}}}")
    p.set_defaults(func=_do_targets)


def table_path(directory: str | Path, name: str) -> Path:
    return Path(directory) / f"{name}.json"


def save_table(directory: str | Path, name: str, table: Mapping[str, Any]) -> Path:
    """Write ``DIR/NAME.json`` (the ``hil table NAME --json`` object); ``--from DIR`` reads it back."""
    path = table_path(directory, name)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_finite(table), indent=2, allow_nan=False) + "\n")
    return path


def _finite(node: Any) -> Any:
    """The table with NaN/inf as null (JSON has neither)."""
    if isinstance(node, Mapping):
        return {k: _finite(v) for k, v in node.items()}
    if isinstance(node, (list, tuple)):
        return [_finite(v) for v in node]
    if isinstance(node, float) and (node != node or abs(node) == float("inf")):
        return None
    return node


def read_table(directory: str | Path, name: str) -> dict[str, Any]:
    path = table_path(directory, name)
    try:
        table = json.loads(path.read_text())
    except OSError as exc:
        raise HilError(f"--from {directory}: no saved table for {name} ({path}: {exc.strerror}; "
                       "`hil validate` saves every vehicle's table)") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise HilError(f"{path}: not a JSON table: {exc}") from None
    if not isinstance(table, dict):
        raise HilError(f"{path}: expected a JSON object (a `hil table --json` table), got {type(table).__name__}")
    return table


def _tables(args, names: list[str]) -> dict[str, dict[str, Any]]:
    if args.from_dir is not None:
        if args.overrides or args.no_bus or args.dbc:
            raise HilError("--from reads saved tables: --set, --no-bus and --dbc do not apply")
        return {n: read_table(args.from_dir, n) for n in names}
    overrides = parse_overrides(args.overrides)
    dbc = args.dbc or DBC_DEFAULT
    Network.from_file(dbc)  # a bad DBC fails once, here
    if len(names) == 1 or args.jobs <= 1:
        return {n: compute_table(n, overrides, not args.no_bus, dbc, progress_factory()) for n in names}
    with worker_pool(min(args.jobs, len(names))) as pool:
        jobs = [pool.submit(compute_table, n, overrides, not args.no_bus, dbc) for n in names]
        try:
            return {n: job.result() for n, job in zip(names, jobs)}
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)  # one failed: do not start the rest
            raise


def _do_targets(args) -> int:
    if args.all == bool(args.names):
        raise HilError("expected vehicle NAME(s) or --all, one of the two")
    names = vehicle_names() if args.all else list(dict.fromkeys(args.names))
    for name in names:
        load_vehicle(name, parse_overrides(args.overrides))  # bad names and --set fail here, before any work
    design = design_targets.load()
    verdicts = {n: design_targets.verdict(t, design) for n, t in _tables(args, names).items()}
    skipped = [n for n, v in verdicts.items() if v.kind is None] if args.all else []
    verdicts = {n: v for n, v in verdicts.items() if n not in skipped}
    if args.json:
        print_json(design_targets.as_json(verdicts))
        return 0
    print("\n".join(design_targets.text_lines(verdicts)))
    if skipped:
        print(f"no powertrain, not judged: {', '.join(skipped)}")
    return 0
