"""The guard of a compiled build (hil.compiled) and the module list of tools/compile."""

import json
import runpy
from pathlib import Path

import pytest

from hil.compiled import check, source_digest, stale

ROOT = Path(__file__).resolve().parents[2]


def write_manifest(tmp_path: Path, modules: dict[str, str]) -> Path:
    manifest = tmp_path / "compiled.json"
    manifest.write_text(json.dumps({"modules": modules}))
    return manifest


def test_without_a_manifest_nothing_is_stale(tmp_path):
    assert stale(tmp_path / "compiled.json", tmp_path) == []
    check(tmp_path / "compiled.json", tmp_path)  # a pure-Python install: no error


def test_a_changed_or_missing_source_is_stale(tmp_path):
    (tmp_path / "pkg").mkdir()
    a, b = tmp_path / "pkg" / "a.py", tmp_path / "pkg" / "b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    manifest = write_manifest(tmp_path, {"pkg/a.py": source_digest(a), "pkg/b.py": source_digest(b),
                                         "pkg/gone.py": "0" * 64})
    assert stale(manifest, tmp_path) == ["pkg/gone.py"]
    a.write_text("x = 1.0\n")
    assert stale(manifest, tmp_path) == ["pkg/a.py", "pkg/gone.py"]


def test_a_stale_build_refuses_to_import_and_says_what_to_run(tmp_path):
    src = tmp_path / "m.py"
    src.write_text("x = 1\n")
    manifest = write_manifest(tmp_path, {"m.py": source_digest(src)})
    check(manifest, tmp_path)
    src.write_text("x = 2\n")
    with pytest.raises(ImportError, match=r"older than their source \(m\.py\).*tools/compile"):
        check(manifest, tmp_path)


def test_the_compiled_modules_exist_and_stay_inside_their_package():
    tool = runpy.run_path(str(ROOT / "tools" / "compile"))
    modules, written = tool["MODULES"], tool["CODECS"].relative_to(ROOT).as_posix()
    assert set(modules) == {"hil", "ecus"} and written in modules["hil"]  # the build writes the codecs
    for package, files in modules.items():
        for f in files:
            assert f.startswith(f"{package}/") and (f == written or (ROOT / f).is_file()), f
        assert "hil/compiled.py" not in files  # the guard is never compiled
