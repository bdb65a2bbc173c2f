"""docs/pytest.md kept true: every ```python block is a test module (all its tests must pass, none may
skip), and every fixture, public method and attribute of the plugin is named on the page.

The blocks run together in one pytest subprocess (a clean interpreter with the plugin loaded from its
entry point, as a user's run has it); each block is then one test here, failing with its own output."""

from __future__ import annotations

import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

import hil.pytest_plugin as plugin
from hil.network import Network
from hil.paths import DBC_DEFAULT

DOC = Path(__file__).resolve().parents[2] / "docs" / "pytest.md"
BLOCK = re.compile(r"^```python\n(.*?)^```", re.M | re.S)
TEST = re.compile(r"^def (test_\w+)\(", re.M)


def blocks() -> list[str]:
    return BLOCK.findall(DOC.read_text())


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory) -> dict[tuple[str, str], tuple[str, str]]:
    """``{(module, test): (outcome, details)}`` of one pytest run over every block."""
    root = tmp_path_factory.mktemp("pytest_md")
    for i, code in enumerate(blocks()):
        (root / f"test_block_{i:02d}.py").write_text(code)
    report = root / "report.xml"
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--rootdir", str(root),
                           "-o", "addopts=", f"--junitxml={report}", str(root)],
                          cwd=root, capture_output=True, text=True, timeout=300)
    assert report.exists(), proc.stdout + proc.stderr
    found = {}
    for case in ET.parse(report).iter("testcase"):
        bad = [child for child in case if child.tag in ("failure", "error", "skipped")]
        found[(case.get("classname").rpartition(".")[2], case.get("name"))] = (
            bad[0].tag if bad else "passed", "\n".join((c.get("message") or "") + "\n" + (c.text or "") for c in bad))
    return found


def test_the_page_has_examples():
    assert len(blocks()) >= 15
    assert all(TEST.search(code) for code in blocks()), "a ```python block without a test function"


@pytest.mark.parametrize("i", range(len(blocks())), ids=[TEST.findall(code)[0] for code in blocks()])
def test_example(outcomes, i):
    module = f"test_block_{i:02d}"
    for name in TEST.findall(blocks()[i]):
        outcome, details = outcomes.get((module, name), ("not run", "not collected"))
        assert outcome == "passed", f"docs/pytest.md, block {i} ({module}), {name}: {outcome}\n{details}"


def fixtures() -> list[str]:
    return [name for name, value in vars(plugin).items()
            if type(value).__name__ == "FixtureFunctionDefinition" or hasattr(value, "_pytestfixturefunction")]


def test_every_fixture_method_and_attribute_is_documented():
    text = DOC.read_text()
    assert set(fixtures()) == {"bench", "can_bus", "faults", "hil_network"}
    bench = plugin.HilBench(Network.from_file(DBC_DEFAULT))
    objects = {"bench": bench, "can_bus": plugin.CanBusProbe(bench), "faults": plugin.FaultPlan(bench)}
    missing = [f"`{name}`" for name in fixtures() if f"`{name}`" not in text]
    for prefix, obj in objects.items():
        public = {n for n in dir(type(obj)) if not n.startswith("_")} | {n for n in vars(obj) if not n.startswith("_")}
        missing += [f"{prefix}.{n}" for n in sorted(public) if f"{prefix}.{n}" not in text]
    missing += [f"`{n}`" for n in plugin.__all__ if f"`{n}`" not in text]
    missing += [f"--{o}" for o in ("hil-realtime", "hil-bus", "hil-channel") if f"--{o}" not in text]
    assert not missing, f"docs/pytest.md does not name {', '.join(missing)}"
