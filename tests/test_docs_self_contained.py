"""The repository's text stands on its own: no pointer outside the checkout, and every citation of the
model and vehicle specifications goes to the project's own pages (docs/models.md, docs/vehicles.md).

tools/repoint-model-citations rewrites the old citations; run it after merging a branch that adds some.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: a path into the shared folder beside the checkout
OUTSIDE = re.compile(r"\.\./shared")
#: the specification and design files outside the checkout (the project's pages are lower case under docs/)
OLD_SPEC = re.compile(r"(?<![\w-])(?:MODELS|VEHICLES|DESIGN|STYLE)\.md")
#: files a tool generates may be left out here (none today: docs/validation.md, regenerated after the
#: citations were re-pointed, is held to the same rule)
GENERATED: tuple[str, ...] = ()


def tracked_text_files() -> list[tuple[str, str]]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True).stdout
    files = []
    for name in out.decode().split("\0"):
        if not name or (GENERATED and name.startswith(GENERATED)):
            continue
        path = ROOT / name
        if not path.is_file():
            continue
        data = path.read_bytes()
        if b"\0" in data:
            continue  # binary
        try:
            files.append((name, data.decode("utf-8")))
        except UnicodeDecodeError:
            continue  # not text
    return files


def offenders(pattern: re.Pattern) -> list[str]:
    found = []
    for name, text in tracked_text_files():
        for n, line in enumerate(text.splitlines(), 1):
            if pattern.search(line):
                found.append(f"{name}:{n}: {line.strip()[:120]}")
    return found


def test_no_pointer_outside_the_repository():
    bad = offenders(OUTSIDE)
    assert not bad, "paths outside the repository:\n" + "\n".join(bad)


def test_spec_citations_point_to_the_project_pages():
    bad = offenders(OLD_SPEC)
    assert not bad, ("citations of the old specification files (run tools/repoint-model-citations):\n"
                     + "\n".join(bad))


def test_the_project_pages_exist_with_the_cited_sections():
    models = (ROOT / "docs" / "models.md").read_text(encoding="utf-8")
    for n in range(1, 12):
        assert re.search(rf"^## §{n}\. \S", models, re.M), f"docs/models.md: no heading '## §{n}. ...'"
    assert (ROOT / "docs" / "vehicles.md").is_file()
