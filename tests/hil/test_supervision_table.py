"""docs/supervision.md is generated from the plant ECUs (tools/supervision-table) and is current."""

from pathlib import Path

from hil.supervision_table import markdown, rows
from tests.tool_scripts import load_tool

ROOT = Path(__file__).resolve().parents[2]


def test_docs_supervision_is_current():
    assert (ROOT / "docs" / "supervision.md").read_text() == markdown(), \
        "docs/supervision.md is stale: .venv/bin/python tools/supervision-table"


def test_every_command_a_plant_ecu_acts_on_has_a_row():
    table = rows()
    commands = {(node, msg) for node, _, msg, *_ in table}
    assert {("MCU", "HVSC_MotorCmd"), ("ECM", "HVSC_EngineCmd"), ("GCU", "HVSC_GenCmd"), ("GCU", "HVSC_EngineCmd"),
            ("VDS", "HVSC_BrakeCmd")} <= commands
    assert all(row[3] == "30 ms" for row in table)  # 3 cycle times of 10 ms: the DBC sets no GenSigTimeoutTime


def test_the_tool_writes_the_same_text():
    module = load_tool("supervision-table")
    assert module.DOC == ROOT / "docs" / "supervision.md"
