"""docs/api.md kept true: its ```python blocks run in order, in one fresh interpreter (as a notebook
would run them), and their asserts hold; ``import hil`` does not import the API until it is used."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

DOC = Path(__file__).resolve().parents[2] / "docs" / "api.md"
BLOCK = re.compile(r"^```python\n(.*?)^```", re.M | re.S)


def test_the_page_runs_as_a_notebook(tmp_path):
    blocks = BLOCK.findall(DOC.read_text())
    assert len(blocks) >= 4
    script = tmp_path / "api_md.py"
    script.write_text("\n".join(blocks))
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert abs(float(proc.stdout.split()[0]) - 64.2) / 64.2 < 0.01


def test_import_hil_leaves_the_api_for_later():
    code = "import sys, hil; print('hil.api' in sys.modules, 'hil.runtime.runner' in sys.modules, callable(hil.run))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ["False", "False", "True"], out.stderr
