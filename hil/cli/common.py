"""Options and output shared by the subcommands."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Mapping
from typing import Any

from hil.errors import HilError
from hil.network import Network
from hil.overrides import parse_overrides
from hil.paths import DBC_DEFAULT
from hil.vehicles import Vehicle, load_vehicle


def add_vehicle_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", metavar="NAME", help="vehicle name (see `hil list`)")
    parser.add_argument("--set", dest="overrides", action="append", metavar="KEY.PATH=VALUE",
                        help="override a vehicle-file value (repeatable)")
    parser.add_argument("--dbc", default=str(DBC_DEFAULT), metavar="FILE", help="network definition")
    parser.add_argument("--json", action="store_true", help="print JSON (the results contract)")


def load(args) -> tuple[Vehicle, Network]:
    """Vehicle and network named by the common options (each validated, errors are HilError)."""
    vehicle = load_vehicle(args.name, parse_overrides(args.overrides))
    return vehicle, Network.from_file(args.dbc)


def progress_factory() -> Callable[[str, float], Callable[[float], None] | None]:
    """A tqdm bar per run on a terminal; nothing otherwise."""
    if not sys.stderr.isatty():
        return lambda label, total: None
    from tqdm import tqdm

    def factory(label: str, total_s: float):
        bar = tqdm(total=round(total_s), desc=label, unit="s", leave=False, file=sys.stderr)

        def update(t_s: float) -> None:
            bar.update(round(t_s) - bar.n)
            if t_s >= total_s:
                bar.close()
        return update
    return factory


def warn_backsteps(reader) -> None:
    """Tell the user what reading the trace noticed (``TraceReader.warnings``: reordered frames, lines
    python-can skipped, an ASC without its end)."""
    for warning in reader.warnings():
        print(f"hil: warning: {warning}", file=sys.stderr)


def real_time_factor(text: str) -> float | None:
    """``--speed``: a positive real-time factor, or ``max`` (None: no pacing)."""
    if text == "max":
        return None
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not value > 0:
        raise HilError(f"--speed {text}: expected a positive real-time factor (1.0) or max")
    return value


def print_json(data: Any) -> None:
    json.dump(data, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def _fmt(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def print_mapping(title: str, rows: Mapping[str, Any], indent: str = "") -> None:
    """A nested mapping as aligned ``key  value`` lines."""
    print(f"{indent}{title}")
    width = max((len(k) for k in rows), default=0)
    for key, value in rows.items():
        if isinstance(value, Mapping):
            print_mapping(f"{key}:", value, indent + "  ")
        else:
            print(f"{indent}  {key:<{width}}  {_fmt(value)}")


def _flat(row: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """A nested mapping as ``{"a.b": value}``."""
    out: dict[str, Any] = {}
    for key, value in row.items():
        if isinstance(value, Mapping):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def print_columns(rows: Mapping[str, Mapping[str, Any]], indent: str = "") -> None:
    """Sections side by side: one column per key of ``rows``, one line per metric
    (nested metrics as ``losses_kj.engine``)."""
    names = list(rows)
    flat = {n: _flat(rows[n]) for n in names}
    metrics = list(dict.fromkeys(k for r in flat.values() for k in r))
    width = max((len(m) for m in metrics), default=0)
    print(f"{indent}{'':<{width}}  " + "  ".join(f"{n:>10}" for n in names))
    for m in metrics:
        cells = [_fmt(flat[n][m]) if m in flat[n] else "" for n in names]
        print(f"{indent}{m:<{width}}  " + "  ".join(f"{c:>10}" for c in cells))
