"""``hil``: the command line. One module per subcommand, each with ``add_subparser``."""

from __future__ import annotations

import argparse
import logging
import signal
import sys
from importlib import import_module

from hil import __version__
from hil.errors import HilError
from hil.mf4_import import import_can_without_asammdf

SUBCOMMANDS = ("run", "table", "list", "validate", "plot", "ecu", "decode", "replay", "sweep", "report", "targets",
               "monitor", "gateway")
EXIT_BAD_INPUT = 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hil", description="CAN-bus HIL bench for hybrid powertrains")
    parser.add_argument("--version", action="version", version=f"powertrain-hil {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in SUBCOMMANDS:
        import_module(f"hil.cli.{name}").add_subparser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """The command; a Ctrl-C from the start (the subcommands' imports) to the end is one line, exit 130."""
    try:
        return _main(argv)
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)  # RunInterrupted: the logs were closed first
        print("hil: interrupted" if signum == signal.SIGINT else f"hil: stopped by {signal.Signals(signum).name}",
              file=sys.stderr)
        return 128 + signum


def _main(argv: list[str] | None) -> int:
    import_can_without_asammdf()  # asammdf only for MF4 traces (hil.mf4_import)
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.debug else logging.WARNING, format="%(levelname)s: %(message)s")
    if not args.debug:  # python-can logs its own errors before raising them; we print one message
        logging.getLogger("can").setLevel(logging.CRITICAL)
    try:
        return args.func(args) or 0
    except HilError as exc:
        if args.debug:
            raise
        print(f"hil: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        return 0
