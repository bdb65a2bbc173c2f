"""examples/foreign_hvsc: an HVSC that knows only the DBC replaces ours on a real (multicast) bus."""

import ast
import importlib.util
import json
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from tests.realtime_runs import bench_json, netns_available, run_in_netns

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "foreign_hvsc" / "hvsc.py"
DURATION_S = 16  # the `launch_cycle` of tests/conftest.py


def imported_roots(path: Path) -> set[str]:
    roots = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            roots |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            roots.add("." if node.level else node.module.split(".")[0])
    return roots


def test_the_example_knows_only_the_dbc_python_can_and_cantools():
    roots = imported_roots(EXAMPLE)
    assert not roots & {"hil", "ecus", "."}, roots
    assert {"can", "cantools"} <= roots


def test_the_example_crc_is_sae_j1850():
    spec = importlib.util.spec_from_file_location("foreign_hvsc", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    from hil.e2e import crc8_j1850
    assert module.crc8_j1850(b"123456789") == 0x4B
    for data in (bytes(7), b"\xff" * 7, bytes(range(7)), b"\x12\x34\x56\x78\x9a\xbc\xde"):
        assert module.crc8_j1850(data) == crc8_j1850(data)


@pytest.mark.slow
@pytest.mark.realtime
@pytest.mark.skipif(not netns_available(), reason="needs `unshare -n` (a private network namespace)")
def test_foreign_hvsc_drives_the_conventional_car_like_ours(tmp_path, launch_cycle):
    py = shlex.quote(sys.executable)
    log = tmp_path / "hvsc.err"
    script = (f"{py} {shlex.quote(str(EXAMPLE))} --dbc dbc/powertrain.dbc --bus udp_multicast "
              f"--channel 239.74.163.2 --duration {DURATION_S + 5} >{shlex.quote(str(log))} 2>&1 & hvsc=$!; "
              f"sleep 1; {py} -m hil.cli run conv-100kw --cycle {shlex.quote(str(launch_cycle))} --json "
              f"--realtime --processes --without HVSC --bus udp_multicast; rc=$?; "
              f"wait $hvsc; echo \"hvsc exit $?\" >&2; exit $rc")
    proc = run_in_netns(script, 180, cwd=ROOT)
    hvsc_out = log.read_text()
    assert "hvsc exit 0" in proc.stderr, proc.stderr + hvsc_out
    rt = bench_json(proc, hvsc_out)  # this test is about the foreign HVSC driving the car, not timing

    lockstep = subprocess.run([sys.executable, "-m", "hil.cli", "run", "conv-100kw", "--cycle", str(launch_cycle),
                               "--json"],
                              cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert lockstep.returncode == 0, lockstep.stderr
    ls = json.loads(lockstep.stdout)

    timing = rt["timing"]
    assert rt["mode"] == "realtime" and timing["processes"] == 5  # DRIVER ECM TCM VDS + the BENCH process
    assert rt["trace_misses"] == 0 and timing["frames_rejected"] == 0 and timing["frames_lost"] == 0
    for key in ("distance_km", "fuel_wh_per_km"):
        assert rt["metrics"][key] == pytest.approx(ls["metrics"][key], rel=0.01), key
    assert ls["metrics"]["distance_km"] > 0.05  # the car moved: the foreign HVSC's torque requests arrived
    assert "HVSC_EngineCmd" not in timing["messages"]  # our processes did not send it; the foreign one did
    assert "DRIVER_Pedals" in timing["messages"]
    assert " 0 rejected" in hvsc_out, hvsc_out
