"""``hil.study.pool``: no worker of either pool outlives its parent, even one killed with SIGKILL; a
spawned worker imports python-can as ``hil`` does (without asammdf)."""

import os
import signal
import subprocess
import sys
import time

import pytest

EXECUTOR = """
import sys, time
from hil.study.pool import worker_pool
with worker_pool(2) as pool:
    futures = [pool.submit(time.sleep, 60) for _ in range(2)]
    time.sleep(1.0)
    print(" ".join(str(p) for p in pool._processes), flush=True)
    time.sleep(60)
"""
SPAWN = """
import sys, time
from hil.study.pool import spawn_pool
if __name__ == "__main__":
    pool = spawn_pool(2)
    pool.map_async(time.sleep, [60, 60], chunksize=1)
    time.sleep(3.0)
    print(" ".join(str(p.pid) for p in pool._pool), flush=True)
    time.sleep(60)
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:  # a zombie is dead, only not yet reaped
        return f.read().split(")")[-1].split()[0] != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
@pytest.mark.parametrize("parent_code", [EXECUTOR, SPAWN], ids=["worker_pool", "spawn_pool"])
def test_workers_die_with_a_killed_parent(parent_code, tmp_path):
    script = tmp_path / "parent.py"  # spawn re-imports the main module: it must be a file
    script.write_text(parent_code)
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    workers = [int(p) for p in parent.stdout.readline().split()]
    assert len(workers) == 2 and all(_alive(p) for p in workers)
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + 5.0
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    survivors = [p for p in workers if _alive(p)]
    for pid in survivors:  # a failing run leaves no orphans behind
        os.kill(pid, signal.SIGKILL)
    assert not survivors


SPAWN_IMPORTS = """
from hil.study.pool import spawn_pool
if __name__ == "__main__":
    with spawn_pool(1) as pool:
        print(pool.apply(eval, ("[__import__('can.io.mf4').io.mf4.asammdf is None, "
                                "'asammdf' in __import__('sys').modules]",)))
"""


def test_a_spawned_worker_imports_python_can_without_asammdf(tmp_path):
    pytest.importorskip("asammdf")
    script = tmp_path / "parent.py"
    script.write_text(SPAWN_IMPORTS)
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[True, False]"
