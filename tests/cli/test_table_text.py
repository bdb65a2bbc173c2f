"""``hil table NAME`` without ``--json``: the text table of every shipped vehicle, from the
saved tables in docs/results (the same mapping ``hil table --json`` prints)."""

import json
from collections.abc import Mapping
from pathlib import Path

import pytest

from hil.cli.common import _fmt
from hil.cli.table import print_table

RESULTS = sorted((Path(__file__).parents[2] / "docs" / "results").glob("*.json"))


def _leaves(node, prefix=""):
    for key, value in node.items():
        if isinstance(value, Mapping):
            yield from _leaves(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def test_every_shipped_vehicle_has_a_saved_table():
    assert len(RESULTS) >= 16


@pytest.mark.parametrize("path", RESULTS, ids=[p.stem for p in RESULTS])
def test_text_table_shows_every_value(path, capsys):
    table = json.loads(path.read_text())
    print_table(table)
    out = capsys.readouterr().out
    for key in table:
        assert key in out
    for name, value in _leaves(table):
        assert name.rsplit(".", 1)[-1] in out, name
        if isinstance(value, float):
            assert _fmt(value) in out, (name, value)
