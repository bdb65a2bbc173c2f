"""tools/suite-durations and tests/durations.json: the modules' recorded times that order the suite."""

from __future__ import annotations

import json
from pathlib import Path
from tests.tool_scripts import load_tool

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    return load_tool("suite-durations")


def test_the_tool_sums_setup_call_and_teardown_per_module(tmp_path):
    tool = _tool()
    lines = ["============ slowest durations ============",
             "12.50s setup    tests/a/test_x.py::test_one",
             "3.25s call     tests/a/test_x.py::test_one[p-1]",
             "0.25s teardown tests/a/test_x.py::test_two",
             "7.00s call     tests/b/test_y.py::TestK::test_three",
             "(3 durations < 0.005s hidden.)"]
    assert tool.module_seconds(lines) == {"tests/a/test_x.py": 16.0, "tests/b/test_y.py": 7.0}
    report, out = tmp_path / "suite.out", tmp_path / "durations.json"
    report.write_text("\n".join(lines))
    assert tool.main([str(report), "--out", str(out)]) == 0
    assert list(json.loads(out.read_text()).items()) == [("tests/a/test_x.py", 16.0), ("tests/b/test_y.py", 7.0)]
    report.write_text("nothing timed here\n")
    assert tool.main([str(report), "--out", str(out)]) == 2


def test_every_recorded_module_exists():
    """A module renamed or removed leaves its record behind: regenerate with tools/suite-durations."""
    recorded = json.loads((ROOT / "tests" / "durations.json").read_text())
    assert recorded and all((ROOT / module).is_file() for module in recorded), \
        [m for m in recorded if not (ROOT / m).is_file()]
