"""hil.faults.table: docs/faults.md, README's kinds sentence and the ``--fault`` help come from the registry."""

from __future__ import annotations

from pathlib import Path

from hil.cli import build_parser
from hil.faults import REGISTRY, kinds_sentence
from tests.tool_scripts import load_tool

ROOT = Path(__file__).resolve().parents[3]


def _tool():
    return load_tool("fault-table")


def test_the_fault_table_in_the_docs_is_current():
    assert (ROOT / "docs" / "faults.md").read_text() == _tool().table(), \
        "docs/faults.md is stale: .venv/bin/python tools/fault-table"


def test_the_table_has_a_row_per_kind():
    rows = [line for line in _tool().table().splitlines() if line.startswith("| `")]
    assert [row.split("`")[1] for row in rows] == list(REGISTRY)


def test_the_readme_lists_every_kind_and_links_the_table():
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert f"Kinds ([docs/faults.md](docs/faults.md): targets, options, effects): {kinds_sentence()};" in readme


def test_the_fault_help_lists_every_kind():
    run = build_parser()._subparsers._group_actions[0].choices["run"]
    assert f"kinds {' '.join(REGISTRY)} (docs/faults.md)" in " ".join(run.format_help().split())
