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


def imported_modules(path: Path) -> set[str]:
    """Every module ``path`` imports, by its dotted name (inside functions too)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
    return names


def test_nothing_below_the_command_line_imports_it():
    """``hil/cli`` is the top floor: the runtime, the study, the API import nothing of it."""
    offenders = {}
    for p in (ROOT / "hil").rglob("*.py"):
        rel = p.relative_to(ROOT)
        if rel.parts[1] == "cli" or rel.name == "__main__.py":
            continue
        found = sorted(m for m in imported_modules(p) if m == "hil.cli" or m.startswith("hil.cli."))
        if found:
            offenders[str(rel)] = found
    assert offenders == {}


#: reads of the calendar clock: banned in hil/ and ecus/ outside hil/runtime/clock.py (runs are stamped by a Clock)
WALL_CLOCK = {("time", "time"), ("time", "time_ns")}
#: every clock read: ECUs receive ``t_s`` and read no clock at all
ANY_CLOCK = WALL_CLOCK | {("time", n) for n in ("monotonic", "monotonic_ns", "perf_counter", "perf_counter_ns",
                                                "process_time", "process_time_ns", "thread_time", "thread_time_ns",
                                                "sleep", "localtime", "gmtime", "ctime", "asctime")} \
    | {("datetime", "now"), ("datetime", "utcnow"), ("datetime", "today"), ("date", "today")}
CLOCK_MODULES = {"time", "datetime"}


def clock_reads(source: str, banned: set[tuple[str, str]]) -> list[tuple[int, str]]:
    """``(line, name)`` of every use of a ``banned`` ``(module, name)``: ``time.time()``, ``time.time``
    passed as a value, under an alias (``import time as t``), imported by name (``from time import
    time``), and ``datetime.now`` through ``datetime``'s classes. Calls through an object
    (``self.time()``) or names that merely contain one (``time_to_speed_s``) are not reads."""
    tree = ast.parse(source)
    modules: dict[str, str] = {}  # local name → clock module (or ``datetime``'s classes)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name in CLOCK_MODULES:
                    modules[a.asname or a.name] = a.name
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module in CLOCK_MODULES:
            for a in node.names:
                if (node.module, a.name) in banned:
                    found.append((node.lineno, f"{node.module}.{a.name}"))
                elif node.module == "datetime" and a.name in ("datetime", "date"):
                    modules[a.asname or a.name] = a.name
    for node in ast.walk(tree):
        if not isinstance(node, ast.Attribute):
            continue
        base = node.value
        if isinstance(base, ast.Name) and base.id in modules:
            owner = modules[base.id]
        elif (isinstance(base, ast.Attribute) and isinstance(base.value, ast.Name)
              and modules.get(base.value.id) == "datetime" and base.attr in ("datetime", "date")):
            owner = base.attr  # datetime.datetime.now
        else:
            continue
        if (owner, node.attr) in banned:
            found.append((node.lineno, f"{owner}.{node.attr}"))
    return sorted(found)


@pytest.mark.parametrize(("source", "reads"), [
    ("import time\nt = time.time()", ["time.time"]),
    ("import time as clock\nstamp = clock.time_ns", ["time.time_ns"]),
    ("from time import time\n", ["time.time"]),
    ("from time import time_ns as now\nnow()", ["time.time_ns"]),
    ("from time import perf_counter\nimport time\ntime.monotonic()", []),
    ("time_to_speed_s(h, 1.0)\nself.time()\nt.time()", []),
    ("def time(): pass\ntime()", []),
])
def test_the_wall_clock_check_finds_every_spelling(source, reads):
    assert [name for _, name in clock_reads(source, WALL_CLOCK)] == reads


@pytest.mark.parametrize(("source", "reads"), [
    ("import time\ntime.perf_counter()\ntime.sleep(1)", ["time.perf_counter", "time.sleep"]),
    ("from datetime import datetime\ndatetime.now()", ["datetime.now"]),
    ("import datetime as dt\ndt.datetime.now()\ndt.date.today()", ["date.today", "datetime.now"]),
    ("from datetime import datetime, timedelta\ndatetime.fromtimestamp(0) + timedelta(1)", []),
])
def test_the_any_clock_check_finds_every_clock(source, reads):
    assert sorted(name for _, name in clock_reads(source, ANY_CLOCK)) == reads


def _offenders(packages: tuple[str, ...], banned: set[tuple[str, str]], allowed: set[str] = frozenset()) -> dict:
    found = {}
    for pkg in packages:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            name = str(path.relative_to(ROOT))
            reads = clock_reads(path.read_text(), banned)
            if reads and name not in allowed:
                found[name] = [f"line {line}: {read}" for line, read in reads]
    return found


def test_no_wall_clock_outside_clock_module():
    """Time lives in hil/runtime/clock.py (and is measured, not used, by the runtime's wall_s)."""
    assert _offenders(("hil", "ecus"), WALL_CLOCK, allowed={"hil/runtime/clock.py"}) == {}


def test_ecus_read_no_clock():
    """An ECU's time is the ``t_s`` its host hands it: nothing in ecus/ reads or waits on a clock."""
    assert _offenders(("ecus",), ANY_CLOCK) == {}
