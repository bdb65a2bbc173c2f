"""``hil decode TRACE``: every frame of a trace as signal values, counter/CRC faults flagged.

Any supported format, or ``-`` for candump lines on standard input
(``candump -L vcan0 | hil decode -``). Frames with ids not in the DBC are
counted in one warning. Signals with a DBC value table show its names
(``HvscState: Ready``; ``--raw`` for the numbers). Error frames, remote frames and
FD frames of a message the DBC makes classical are one line each, as what they are;
a payload cantools cannot decode (a multiplexer value the DBC does not list) is one
``!UNDECODED: why`` line, and the stream goes on.
``--csv OUT`` writes ``time_s,message,signal,value,unit,fault``.
"""

from __future__ import annotations

import csv
import sys

from hil.cli.common import warn_backsteps
from hil.errors import HilError
from hil.frame_check import ERROR_FRAME
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.traces import open_reader
from hil.traces.decode import FrameDecoder, matching_signals, signal_filter, units, value_names


def add_subparser(sub) -> None:
    p = sub.add_parser("decode", help="decode a CAN trace (any format, or - for candump on stdin)")
    p.add_argument("trace", metavar="TRACE", help=".asc .blf .log .trc .mf4 .csv, or - (candump on stdin)")
    p.add_argument("--dbc", default=str(DBC_DEFAULT), metavar="FILE", help="network definition")
    p.add_argument("--signals", default=None, metavar="PATTERN",
                   help="only these signals: comma-separated globs on Signal or Message.Signal")
    p.add_argument("--csv", default=None, metavar="OUT", help="also write the values as CSV")
    p.add_argument("--quiet", action="store_true", help="print only the summary")
    p.add_argument("--raw", action="store_true",
                   help="numbers, not the DBC's value-table names (e.g. HvscState: 1, not Ready)")
    p.set_defaults(func=_do_decode)


def _fmt(value: float) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def _named(names: dict[int, str] | None, value: float):
    """The value-table name of ``value`` if it has one, else the value."""
    if names and float(value).is_integer():
        return names.get(int(value), value)
    return value


def _do_decode(args) -> int:
    network = Network.from_file(args.dbc)
    reader = open_reader(args.trace)
    decoder = FrameDecoder(network)
    wanted = signal_filter(args.signals)
    if args.signals is not None and not matching_signals(network, args.signals):
        raise HilError(f"--signals {args.signals!r}: no signal of {args.dbc} matches "
                       "(globs on Signal or Message.Signal, e.g. 'HVSC_*.*' or VehicleSpeed)")
    names = {} if args.raw else value_names(network)
    unit = units(network)
    out = None if args.quiet else sys.stdout
    table = None
    try:
        if args.csv:
            try:
                table = open(args.csv, "w", newline="")
            except OSError as exc:
                raise HilError(f"--csv {args.csv}: cannot write: {exc.strerror}") from None
            rows = csv.writer(table)
            rows.writerow(["time_s", "message", "signal", "value", "unit", "fault"])
        for msg in reader:
            d = decoder.decode(msg)
            if d is None:
                continue
            if d.kind is not None:  # error, remote and FD frames: shown as what they are, never decoded
                if out is not None and args.signals is None:
                    name = f"  {d.message}" if d.message else ""
                    ident = "---" if d.kind == ERROR_FRAME else f"{d.frame_id:0{8 if d.extended else 3}X}"
                    out.write(f"{d.t_s:12.6f}  {ident}{name}  {d.label()}\n")
                continue
            shown = {k: _named(names.get((d.message, k)), v) for k, v in d.values.items() if wanted(d.message, k)}
            if not shown and not (d.fault and args.signals is None):
                continue
            if out is not None:
                body = ", ".join(f"{k}: {_fmt(v)}{' ' + unit[d.message, k] if unit.get((d.message, k)) else ''}"
                                 for k, v in shown.items())
                flag = f"  !{d.fault.upper()}" if d.fault else ""
                out.write(f"{d.t_s:12.6f}  {d.frame_id:0{8 if d.extended else 3}X}  {d.message}({body}){flag}\n")
            if table is not None:
                for k, v in shown.items():
                    rows.writerow([f"{d.t_s:.6f}", d.message, k, v if isinstance(v, str) else repr(v), unit.get((d.message, k), ""), d.fault or ""])
    finally:
        if table is not None:
            table.close()
    stats = decoder.stats
    print(f"hil decode: {reader.name}: {stats.summary()}", file=sys.stderr)
    warn_backsteps(reader)
    warning = stats.unknown_warning()
    if warning:
        print(f"hil: warning: {warning}", file=sys.stderr)
    return 0
