"""tests/realtime_runs.py: which real-time exits a test about function accepts."""

import json
import subprocess

import pytest

from tests.realtime_runs import MISS_LINE, bench_json


def finished(code: int, stderr: str = "", misses: int = 0, unexplained: int = 0, activations: int = 8000):
    timing = {"deadline_misses": misses, "deadline_misses_unexplained": unexplained, "activations": activations,
              "deadline_miss_list": [], "deadline_misses_explained": [], "stalls": {"count": 0}}
    return subprocess.CompletedProcess([], code, json.dumps({"timing": timing}), stderr)


def test_a_clean_run_and_a_few_unexplained_misses_pass():
    assert bench_json(finished(0))["timing"]["deadline_misses"] == 0
    assert bench_json(finished(1, f"hil: error: 4 {MISS_LINE} (0 explained)", 4, 4))
    assert bench_json(finished(0, "", misses=60, unexplained=0))  # a long stall explains many


@pytest.mark.parametrize("proc", [
    finished(1, "hil: error: something else"),                          # exit 1 for another reason
    finished(1, f"hil: error: 9 {MISS_LINE}", 9, 9),                    # more than 1 in 1000 of 8000
    finished(2, "hil: error: bad option"),
    finished(1, f"Traceback (most recent call last):\n{MISS_LINE}", 1, 1),
])
def test_anything_else_fails(proc):
    with pytest.raises(AssertionError):
        bench_json(proc)
