"""A fault-free drive leaves the input monitoring silent: every shipped electrified vehicle on the UDDS,
HWFET and US06 (``hil run NAME --cycle C --json --log``), its HVSC_Status frames in the candump log never
anything but Ready, or Degraded for ``no_propulsion_power`` (the bottom of the battery's window, which
is not a monitor finding). A monitor that trips on a clean run would change the study's results.

The suite runs the US06, the cycle of the highest power and the fastest SOC moves (7 runs, slow);
``python tests/scenarios/test_clean_runs_electrified.py`` runs all 21 and prints the table, two runs at
a time (all 21 were clean on 2026-12-17, with the SOC-jump fix of de51e68)."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import tempfile
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import can
import pytest

from hil.network import Network
from hil.paths import DBC_DEFAULT

ROOT = Path(__file__).resolve().parents[2]
HIL = str(Path(sys.executable).with_name("hil"))
VEHICLES = ("bev", "series-base", "series-phev", "parallel-bas", "pttr-hev", "pttr-phev", "pttr-phev-b20")
CYCLES = ("udds", "hwfet", "us06")
READY, DEGRADED = 1, 2
NO_PROPULSION_POWER = 0x0101


def hvsc_states(vehicle: str, cycle: str) -> tuple[dict, Counter]:
    """The run's ``--json`` result and how many HVSC_Status frames carried each (HvscState, DiagCode)."""
    status = Network.from_file(DBC_DEFAULT).message("HVSC_Status")
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "run.log"
        proc = subprocess.run([HIL, "run", vehicle, "--cycle", cycle, "--json", "--log", str(log)],
                              capture_output=True, text=True, cwd=ROOT)
        assert proc.returncode in (0, 1), proc.stderr
        seen = Counter()
        for msg in can.CanutilsLogReader(status_lines(log, status.frame_id)):
            if msg.arbitration_id == status.frame_id:
                v = status.physical_values(bytes(msg.data))
                seen[(int(v["HvscState"]), int(v["DiagCode"]))] += 1
    return json.loads(proc.stdout), seen


def status_lines(log: Path, frame_id: int) -> io.StringIO:
    """The candump lines that can hold ``frame_id`` (a standard or an extended ID ending in its hex
    digits), for python-can's reader: it parses these, not the rest (some 99 % of the frames)."""
    tail = f"{frame_id:03X}#"
    with open(log) as f:
        return io.StringIO("".join(line for line in f if tail in line))


def clean(seen: Counter) -> bool:
    return bool(seen) and set(seen) <= {(READY, 0), (DEGRADED, NO_PROPULSION_POWER)}


@pytest.mark.slow
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_a_clean_run_never_leaves_ready(vehicle):
    result, seen = hvsc_states(vehicle, "us06")
    assert "faults" not in result
    assert clean(seen), dict(seen)


def main() -> int:
    work = [(v, c) for v in VEHICLES for c in CYCLES]
    with ThreadPoolExecutor(2) as pool:
        results = list(pool.map(lambda vc: hvsc_states(*vc), work))
    bad = 0
    print(f"{'vehicle':15} {'cycle':6} {'frames':>7}  (HvscState, DiagCode): frames")
    for (v, c), (result, seen) in zip(work, results):
        bad += not clean(seen) or "faults" in result
        states = ", ".join(f"({s}, 0x{d:04X}): {n}" for (s, d), n in sorted(seen.items()))
        print(f"{v:15} {c:6} {sum(seen.values()):7}  {states}  {'ok' if clean(seen) else 'MONITOR TRIPPED'}")
    print(f"{len(work) - bad}/{len(work)} clean")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
