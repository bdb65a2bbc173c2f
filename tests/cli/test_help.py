"""Every subcommand's every option says what it is for (``hil SUB --help``)."""

import argparse

import pytest

from hil.cli import build_parser


def _subcommands():
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


@pytest.mark.parametrize("name", sorted(_subcommands()))
def test_every_option_has_help(name):
    sub = _subcommands()[name]
    silent = [a.option_strings[0] if a.option_strings else a.dest for a in sub._actions
              if not a.help and not isinstance(a, argparse._HelpAction)]
    assert silent == [], f"hil {name}: no help for {silent}"
