"""The wall: ``hil`` never imports ``ecus``; ``ecus`` never imports ``hil``, ``can`` or ``cantools``."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = {"hil": {"ecus"}, "ecus": {"hil", "can", "cantools"}}


def imported_roots(path: Path) -> set[str]:
    roots = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            roots |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_layering(package):
    offenders = {str(p.relative_to(ROOT)): sorted(imported_roots(p) & FORBIDDEN[package])
                 for p in (ROOT / package).rglob("*.py")}
    assert {k: v for k, v in offenders.items() if v} == {}


def test_no_wall_clock_outside_clock_module():
    """Time lives in hil/clock.py (and is measured, not used, by the runtime's wall_s)."""
    allowed = {"hil/clock.py"}
    users = [str(p.relative_to(ROOT)) for pkg in ("hil", "ecus") for p in (ROOT / pkg).rglob("*.py")
             if "time.time(" in p.read_text() and str(p.relative_to(ROOT)) not in allowed]
    assert users == []
