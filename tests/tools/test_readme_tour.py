"""tools/readme-tour: what it runs (the README's tour and the benchmark lines), without running it."""

from __future__ import annotations

from pathlib import Path
from tests.tool_scripts import load_tool

ROOT = Path(__file__).resolve().parents[2]


def _tool():
    return load_tool("readme-tour")


def test_the_tour_runs_every_benchmark_line_once():
    """README.md's tour, then each runnable line of benchmarks/README.md, every benchmark with one run."""
    tool = _tool()
    plan = [command for command, _ in tool.tour_plan(ROOT)]
    tour = [command for command, _ in tool.tour_commands(ROOT / "README.md")]
    assert plan[:len(tour)] == [tool.once(c, ROOT) for c in tour]
    benchmarks = [c for c in plan if c.startswith(".venv/bin/python benchmarks/")]
    assert ".venv/bin/python benchmarks/lockstep.py --runs 1" in benchmarks  # the README's line, once
    assert ".venv/bin/python benchmarks/lockstep.py --cycle us06 --runs 1 --check-order" in benchmarks
    assert ".venv/bin/python benchmarks/table.py --vehicle conv-84kw --runs 1" in benchmarks
    assert len(benchmarks) == len(set(benchmarks)) >= 7
    assert all("--runs 1" in c or "--pairs 1" in c for c in benchmarks)
    for script in {c.split()[1] for c in benchmarks}:
        assert (ROOT / script).is_file(), script


def test_benchmark_lines_are_commands_not_synopses_or_output(tmp_path):
    tool = _tool()
    (tmp_path / "README.md").write_text(
        "# B\n\n`.venv/bin/python benchmarks/realtime.py` inline\n\n```\n"
        ".venv/bin/python benchmarks/lockstep.py --runs 5   # five\n"
        ".venv/bin/python benchmarks/startup.py [--pairs 7]\n```\n\n```\n{\"frames\": 1}\n```\n\n"
        "```sh\n.venv/bin/python benchmarks/startup.py --command list\n```\n")
    assert tool.benchmark_commands(tmp_path / "README.md") == [
        (".venv/bin/python benchmarks/lockstep.py --runs 5", "five"),
        (".venv/bin/python benchmarks/startup.py --command list", "")]
    assert tool.once(".venv/bin/python benchmarks/lockstep.py --runs 5", ROOT) == \
        ".venv/bin/python benchmarks/lockstep.py --runs 1"
    assert tool.once(".venv/bin/python benchmarks/startup.py --command list", ROOT) == \
        ".venv/bin/python benchmarks/startup.py --command list --pairs 1"
    assert tool.once(".venv/bin/hil list", ROOT) == ".venv/bin/hil list"
