"""Stall monitor: stalls from canary wake-ups, misses told apart by them, steal time from /proc/stat."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from hil.runtime.processes import merge
from hil.runtime.stall_monitor import (Miss, Stall, StallMonitor, calibrated_period_ns, classify, detect_stalls,
                                       episodes, parse_steal, stall_summary, steal_ms, timing_keys)

MS = 1_000_000


def test_regular_wakeups_are_no_stall():
    assert detect_stalls([k * MS for k in range(100)]) == []
    assert detect_stalls([0, MS, 3 * MS, 4 * MS]) == []  # 2 ms between wake-ups: 1 ms late, under the 2 ms threshold


def test_a_late_wakeup_is_a_stall_from_its_due_time():
    wakeups = [0, MS, 2 * MS, 10 * MS, 11 * MS]
    assert detect_stalls(wakeups, cpu=1) == [Stall(1, 3 * MS, 10 * MS)]


def test_stalls_that_touch_merge_and_apart_stay_apart():
    merged = detect_stalls([0, 5 * MS, 10 * MS])        # 1..5 and 6..10 ms: one period apart
    assert merged == [Stall(None, MS, 10 * MS)]
    apart = detect_stalls([0, 5 * MS, 6 * MS, 7 * MS, 12 * MS])
    assert apart == [Stall(None, MS, 5 * MS), Stall(None, 8 * MS, 12 * MS)]


def test_a_miss_is_explained_by_an_overlapping_stall_of_its_cpu():
    miss = Miss(due_ns=100 * MS, node="ECM", late_ns=8 * MS, cpu=0)
    same_cpu = Stall(0, 99 * MS, 108 * MS)
    other_cpu = Stall(1, 99 * MS, 108 * MS)
    explained, unexplained = classify([miss], [other_cpu, same_cpu])
    assert explained == [(miss, same_cpu)] and unexplained == []
    assert classify([miss], [other_cpu]) == ([], [miss])


def test_an_unknown_cpu_matches_a_stall_of_any_cpu():
    miss = Miss(100 * MS, "HVSC", 6 * MS, cpu=None)
    stall = Stall(1, 101 * MS, 106 * MS)
    assert classify([miss], [stall]) == ([(miss, stall)], [])
    unpinned = Stall(None, 101 * MS, 106 * MS)  # a canary that could not be pinned
    assert classify([Miss(100 * MS, "HVSC", 6 * MS, cpu=0)], [unpinned])[1] == []


def test_a_stall_before_or_after_a_miss_does_not_explain_it():
    miss = Miss(100 * MS, "ECM", 6 * MS, cpu=0)
    before, after = Stall(0, 80 * MS, 95 * MS), Stall(0, 110 * MS, 130 * MS)
    assert classify([miss], [before, after]) == ([], [miss])
    # within the slack (one canary period) it still does: the canary sees a stall's start only to a period
    assert classify([miss], [Stall(0, 107 * MS, 120 * MS)])[0]


def test_the_longest_overlapping_stall_is_the_explanation_and_episodes_group_by_it():
    long_, short = Stall(0, 99 * MS, 125 * MS), Stall(0, 104 * MS, 107 * MS)
    misses = [Miss(100 * MS, "ECM", 25 * MS, 0), Miss(110 * MS, "TCM", 15 * MS, 0), Miss(300 * MS, "VDS", 6 * MS, 0)]
    explained, unexplained = classify(misses, [short, long_])
    assert [s for _, s in explained] == [long_, long_] and unexplained == [misses[2]]
    assert episodes(explained) == [{"stall": {"cpu": 0, "t_s": 0.099, "ms": 26.0}, "misses": 2,
                                    "nodes": ["ECM", "TCM"], "late_max_ms": 25.0}]


PROC_STAT = """cpu  4144174 23383 136574 842558 5069 0 3432 8722 0 0
cpu0 2001634 12361 60159 500223 1342 0 1334 4357 0 0
cpu1 2142540 11022 76414 342335 3727 0 2098 4365 0 0
intr 123 4 5
ctxt 999
"""


def test_steal_is_the_eighth_column_of_each_cpu_row():
    assert parse_steal(PROC_STAT) == {"cpu": 8722, "cpu0": 4357, "cpu1": 4365}
    later = parse_steal(PROC_STAT.replace("4357", "4360").replace("8722", "8726").replace("4365", "4366"))
    assert steal_ms(parse_steal(PROC_STAT), later, ticks_per_s=100) == {"cpu": 40.0, "cpu0": 30.0, "cpu1": 10.0}


def test_timing_keys_add_up_and_without_a_monitor_every_miss_is_unexplained():
    misses = [Miss(100 * MS, "ECM", 8 * MS, 0), Miss(500 * MS, "ECM", 8 * MS, 0)]
    stalls = [Stall(0, 99 * MS, 109 * MS), Stall(1, 700 * MS, 703 * MS)]
    keys = timing_keys(misses, stalls, "2 canaries", {"cpu": 50.0, "cpu0": 20.0, "cpu1": 30.0})
    assert keys["deadline_misses"] == 2 and keys["deadline_misses_unexplained"] == 1
    assert keys["stalls"] == stall_summary(stalls) == {"count": 2, "longest_ms": 10.0, "total_ms": 13.0}
    assert keys["steal_ms"] == 50.0 and keys["steal_ms_per_cpu"] == {"cpu0": 20.0, "cpu1": 30.0}
    assert sum(e["misses"] for e in keys["deadline_misses_explained"]) == 1
    off = timing_keys(misses, None, "off", None)
    assert off["deadline_misses_unexplained"] == 2 and off["steal_ms"] is None and off["stalls"]["count"] == 0


def _report(node, misses, stalls=None):
    timing = {"messages": {}, "activation_late_p99_ms": {}, "deadline_misses": len(misses), "activations": 100,
              "frames_lost": 0, "frames_rejected": 0, "frames_received": 0}
    return {"history": {"t_s": [0.0, 0.01]}, "timing": timing, "misses": misses, "stalls": stalls,
            "stall_monitor": "2 canaries", "steal_ms": {"cpu": 10.0, "cpu0": 10.0}}


def test_merge_explains_every_process_s_misses_by_the_bench_s_stalls():
    parent = _report("BENCH", [], stalls=[[0, 99 * MS, 109 * MS]])
    ecm = _report("ECM", [[100 * MS, "ECM", 8 * MS, 0]])
    tcm = _report("TCM", [[400 * MS, "TCM", 8 * MS, 1]])
    _, timing = merge(parent, [ecm, tcm])
    assert timing["activations"] == 300 and timing["deadline_misses"] == 2
    assert timing["deadline_misses_unexplained"] == 1 and timing["stalls"]["count"] == 1
    assert [m["node"] for m in timing["deadline_miss_list"]] == ["ECM", "TCM"] and timing["steal_ms"] == 10.0


@pytest.mark.realtime
def test_the_canaries_start_watch_and_stop():
    with StallMonitor() as monitor:
        assert monitor.count >= 1 and "canaries" in monitor.describe()
        time.sleep(0.3)
    assert monitor.stalls is not None and monitor.procs == []
    assert all(s.end_ns > s.start_ns for s in monitor.stalls)
    monitor.stop()  # idempotent


@pytest.mark.realtime
def test_a_canary_says_what_the_os_allowed_and_reports_json():
    proc = subprocess.Popen([sys.executable, "-m", "hil.runtime.stall_monitor", "0", str(MS), str(2 * MS)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    ready = proc.stdout.readline().split()
    out, _ = proc.communicate("", timeout=10)
    assert ready[0] == "READY" and set(ready[1:-1]) <= {"pinned", "fifo"}
    assert ready[-1].startswith("period_ns=") and int(ready[-1][10:]) % MS == 0 and int(ready[-1][10:]) >= MS
    assert isinstance(json.loads(out), list)


def test_a_canary_whose_wake_up_costs_more_than_its_share_wakes_less_often():
    assert calibrated_period_ns(20_000) == MS  # the host: 20 µs a wake-up is 2 % of 1 ms
    assert calibrated_period_ns(50_000) == MS  # exactly 5 %
    assert calibrated_period_ns(50_001) == 2 * MS
    assert calibrated_period_ns(300_000) == 6 * MS  # software emulation: 0.3 ms a wake-up
    assert calibrated_period_ns(300_000, share=0.5) == MS


def _hil_run(*extra):
    cmd = [sys.executable, "-m", "hil.cli", "run", "conv-100kw", "--cycle", "udds", "--duration", "3",
           "--realtime", "--bus", "virtual", "--json", *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    timing = json.loads(proc.stdout)["timing"]
    # the exit code follows the unexplained misses only
    assert proc.returncode == (1 if timing["deadline_misses_unexplained"] else 0), proc.stderr
    return timing


@pytest.mark.slow
@pytest.mark.realtime
def test_a_real_time_run_reports_its_stalls_and_explains_its_misses():
    timing = _hil_run()
    assert timing["activations"] > 300 * 5  # 301 ticks of at least five 10 ms ECUs
    misses, unexplained = timing["deadline_misses"], timing["deadline_misses_unexplained"]
    explained = sum(e["misses"] for e in timing["deadline_misses_explained"])
    assert 0 <= unexplained <= misses and explained + unexplained == misses
    assert set(timing["stalls"]) == {"count", "longest_ms", "total_ms"}
    assert timing["stalls"]["longest_ms"] <= timing["stalls"]["total_ms"] or timing["stalls"]["count"] == 0
    assert timing["steal_ms"] is None or timing["steal_ms"] >= 0
    assert "canaries" in timing["stall_monitor"]
    off = _hil_run("--no-stall-monitor")
    assert off["stall_monitor"].startswith("off") and off["deadline_misses_unexplained"] == off["deadline_misses"]
    assert off["stalls"]["count"] == 0 and off["steal_ms"] is None


@pytest.mark.realtime
def test_a_canary_stopped_for_20_ms_reports_a_stall_of_about_20_ms():
    proc = subprocess.Popen([sys.executable, "-m", "hil.runtime.stall_monitor", "0", str(MS), str(2 * MS)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    proc.stdout.readline()
    time.sleep(0.1)
    os.kill(proc.pid, signal.SIGSTOP)  # what a hypervisor taking the CPU away looks like to the canary
    time.sleep(0.02)
    os.kill(proc.pid, signal.SIGCONT)
    time.sleep(0.1)
    stalls = [Stall(*row) for row in json.loads(proc.communicate("", timeout=10)[0])]
    assert any(15 <= s.ms <= 200 for s in stalls), stalls


def test_a_run_whose_canaries_cannot_start_goes_on_and_says_so(monkeypatch):
    from hil.network import Network
    from hil.paths import DBC_DEFAULT
    from hil.runtime import realtime
    from hil.runtime.bench_control import BenchEcu
    from hil.buses.connect import python_can_connect

    def refuse(self):
        raise OSError("no canaries here")
    monkeypatch.setattr(realtime.StallMonitor, "start", refuse)
    transport = realtime.RealtimeTransport(Network.from_file(DBC_DEFAULT), [BenchEcu("udds")],
                                           python_can_connect("virtual", "t"),
                                           stall_monitor=True)
    try:
        assert transport.monitor is None and transport.stalls() is None
        assert transport.monitor_description().startswith("unavailable (no canaries here)")
    finally:
        transport.close()
