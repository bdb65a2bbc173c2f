"""hil.mf4_import: the ``hil`` command imports asammdf (and pandas) only for an MF4 trace.

Each check runs in a fresh interpreter: the pytest process imported python-can, asammdf with it,
long before."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("asammdf")

ROOT = Path(__file__).resolve().parents[2]
HIL = str(Path(sys.executable).with_name("hil"))


def python(code: str, cwd: Path = ROOT) -> str:
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def test_python_can_is_imported_without_asammdf_and_asammdf_works_afterwards():
    out = python("import sys\n"
                 "from hil.mf4_import import import_can_without_asammdf\n"
                 "import_can_without_asammdf()\n"
                 "import can.io.mf4\n"
                 "print(can.io.mf4.asammdf is None, 'asammdf' in sys.modules, 'pandas' in sys.modules)\n"
                 "import asammdf\n"
                 "print(asammdf.__name__)")
    assert out.splitlines() == ["True False False", "asammdf"]


def test_load_mf4_gives_python_can_its_mf4_logger_and_reader_back(tmp_path):
    out = python("import sys\n"
                 "from hil.mf4_import import import_can_without_asammdf, load_mf4\n"
                 "import_can_without_asammdf()\n"
                 "import can\n"
                 "try:\n"
                 "    can.Logger('before.mf4')\n"
                 "except NotImplementedError:\n"
                 "    print('no mf4 before')\n"
                 "load_mf4()\n"
                 "log = can.Logger('x.mf4')  # python-can's suffix table: the class of the first import\n"
                 "log.on_message_received(can.Message(arbitration_id=0x80, data=b'\\x01\\x02', timestamp=1.0))\n"
                 "log.stop()\n"
                 "print([(m.arbitration_id, bytes(m.data)) for m in can.LogReader('x.mf4')])", cwd=tmp_path)
    assert out.splitlines() == ["no mf4 before", "[(128, b'\\x01\\x02')]"]


def test_a_program_that_imported_python_can_itself_keeps_it_as_it_was():
    out = python("import can.io.mf4\n"
                 "from hil.mf4_import import import_can_without_asammdf, load_mf4\n"
                 "import_can_without_asammdf(); load_mf4()\n"
                 "print(can.io.mf4.asammdf is not None)")
    assert out == "True"


def test_the_command_imports_asammdf_only_for_an_mf4_trace(tmp_path):
    listed = python("import sys\n"
                    "from hil.cli import main\n"
                    "main(['list'])\n"
                    "print('imported:', [m for m in ('asammdf', 'pandas') if m in sys.modules])")
    assert listed.splitlines()[-1] == "imported: []"
    log = tmp_path / "r.mf4"
    run = subprocess.run([HIL, "run", "glider", "--cycle", "udds", "--duration", "2", "--log", str(log)],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert run.returncode == 0, run.stderr
    decoded = subprocess.run([HIL, "decode", str(log), "--signals", "DRIVER_Pedals.*"],
                             capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert decoded.returncode == 0, decoded.stderr
    assert decoded.stdout.count("DRIVER_Pedals(") == 200, decoded.stdout[-500:]  # 2 s at 10 ms
