"""Real-time benchmarks over udp_multicast in a private network namespace.

1. conv-100kw over the first 120 s of the UDDS, every ECU its own process
   (``hil run --realtime --processes``): jitter p99 of the 10 ms messages,
   deadline misses (explained by a machine stall or not: the run's own stall
   monitor, ``hil/runtime/stall_monitor.py``), stalls, steal time, lost frames,
   and fuel/distance against lockstep.
2. Recorder load test: a sender process offers 40 eight-byte frames every
   10 ms (4,000 frames/s, ~100 % of a 500 kbit/s bus at worst-case stuffing)
   for 30 s; the bench's recorder logs them in candump format; lost = sent − logged.

Usage: .venv/bin/python benchmarks/realtime.py [--seconds 120] [--runs 3] [--load-seconds 30]
Re-executes itself inside ``unshare -n`` (root needed); prints a JSON line last, with
``criteria``: issue 18's targets, each with the measured value and whether it holds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NETNS = 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec "$@"'
GROUP = "239.74.163.2"
SENDER = r"""
import sys, time, can
n_per_tick, seconds = int(sys.argv[1]), float(sys.argv[2])
bus = can.Bus(interface="udp_multicast", channel=sys.argv[3])
time.sleep(1.0)
t0 = time.perf_counter_ns(); sent = 0
for k in range(int(seconds * 100)):
    while time.perf_counter_ns() < t0 + k * 10_000_000:
        time.sleep(0.0002)
    for i in range(n_per_tick):
        bus.send(can.Message(arbitration_id=0x600 + i, data=sent.to_bytes(8, "little"), is_extended_id=False))
        sent += 1
print(sent); bus.shutdown()
"""

def miss_instants(misses: list[dict]) -> list[dict]:
    """Deadline misses merged into episodes (dues within 15 ms of each other): when, which nodes, how late.
    Many nodes late at once is a machine stall; one node alone would be a slow ECU."""
    episodes: list[dict] = []
    for m in sorted(misses, key=lambda m: m["t_s"]):
        if episodes and m["t_s"] - episodes[-1]["until_s"] <= 0.015:
            e = episodes[-1]
        else:
            e = {"t_s": m["t_s"], "until_s": m["t_s"], "nodes": set(), "max_late_ms": 0.0, "misses": 0}
            episodes.append(e)
        e["until_s"] = m["t_s"]
        e["nodes"].add(m["node"])
        e["max_late_ms"] = max(e["max_late_ms"], round(m["late_ms"], 1))
        e["misses"] += 1
    return [{**e, "t_s": round(e["t_s"], 3), "until_s": round(e["until_s"], 3), "nodes": sorted(e["nodes"])}
            for e in episodes]


#: issue 18's targets for the six-process run
JITTER_P99_MS = 0.5
FUEL_DISTANCE_PCT = 1.0
LATENCY_SPREAD_MS = 1.0


def lockstep_reference(seconds: float):
    """The lockstep run of the same vehicle and cycle prefix (metrics only)."""
    from hil.cycles import load_cycle, truncate
    from hil.network import Network
    from hil.paths import DBC_DEFAULT
    from hil.runtime.runner import run_lockstep
    from hil.vehicles import load_vehicle

    return run_lockstep(load_vehicle("conv-100kw"), truncate(load_cycle("udds"), seconds),
                        Network.from_file(DBC_DEFAULT))


def cycle_processes(seconds: float, ls) -> dict:
    from hil.cycles import load_cycle
    from hil.network import Network
    from hil.paths import DBC_DEFAULT
    from hil.runtime.ecu_process import EcuRun
    from hil.runtime.runner import run_processes
    from hil.vehicles import load_vehicle

    vehicle, network = load_vehicle("conv-100kw"), Network.from_file(DBC_DEFAULT)
    rt = run_processes(vehicle, load_cycle("udds"), network, "udp_multicast", GROUP, seconds,
                       EcuRun("conv-100kw", cycle="udds"))
    ten_ms = {n: m for n, m in rt.timing["messages"].items() if abs(m["mean_period_ms"] - 10) < 1}
    return {"seconds": seconds, "processes": rt.timing["processes"], "trace_misses": rt.trace_misses,
            "jitter_p99_ms_worst": max(m["jitter_p99_ms"] for m in ten_ms.values()),
            "jitter_p50_ms_worst": max(m["jitter_p50_ms"] for m in ten_ms.values()),
            "jitter_max_ms_worst": max(m["jitter_max_ms"] for m in ten_ms.values()),
            **{key: rt.timing[key] for key in ("activations", "deadline_misses", "deadline_misses_unexplained",
                                               "deadline_misses_explained", "stalls", "steal_ms",
                                               "steal_ms_per_cpu", "stall_monitor")},
            "frames_lost": rt.timing["frames_lost"], "reaction_latency": rt.timing["reaction_latency"],
            "miss_instants": miss_instants(rt.timing["deadline_miss_list"]),
            "fuel_error_pct": 100 * (rt.metrics["fuel_wh_per_km"] / ls.metrics["fuel_wh_per_km"] - 1),
            "distance_error_pct": 100 * (rt.metrics["distance_km"] / ls.metrics["distance_km"] - 1)}


def criteria(runs: list[dict]) -> dict:
    """Issue 18's targets over all runs: each ``{"value": ..., "target": ..., "holds": bool}``. The
    reaction-latency spread of a pair is its largest p99 less its smallest p50 over the runs."""
    def check(value, target, holds):
        return {"value": value, "target": target, "holds": bool(holds)}
    out = {"jitter_p99_ms": check(max(r["jitter_p99_ms_worst"] for r in runs), f"<= {JITTER_P99_MS}",
                                  max(r["jitter_p99_ms_worst"] for r in runs) <= JITTER_P99_MS),
           "deadline_misses_unexplained": check(sum(r["deadline_misses_unexplained"] for r in runs), "0",
                                                all(r["deadline_misses_unexplained"] == 0 for r in runs)),
           "frames_lost": check(sum(r["frames_lost"] for r in runs), "0", all(r["frames_lost"] == 0 for r in runs))}
    for key in ("fuel_error_pct", "distance_error_pct"):
        worst = max((abs(r[key]) for r in runs), default=0.0)
        out[key] = check(round(worst, 4), f"|x| <= {FUEL_DISTANCE_PCT}", worst <= FUEL_DISTANCE_PCT)
    pairs = sorted({p for r in runs for p, v in r["reaction_latency"].items() if "p50_ms" in v})
    for pair in pairs:
        stats = [r["reaction_latency"][pair] for r in runs if "p50_ms" in r["reaction_latency"].get(pair, {})]
        spread = max(s["p99_ms"] for s in stats) - min(s["p50_ms"] for s in stats)
        out[f"reaction {pair}: p99 - p50 over runs (ms)"] = check(round(spread, 3), f"<= {LATENCY_SPREAD_MS}",
                                                                   spread <= LATENCY_SPREAD_MS and len(stats) == len(runs))
    return out


def recorder_load(seconds: float, per_tick: int = 40) -> dict:
    from hil.runtime.bench_control import BenchEcu
    from hil.network import Network
    from hil.paths import DBC_DEFAULT
    from hil.buses.connect import python_can_connect
    from hil.runtime.realtime import RealtimeRun
    from hil.traces.candump import CandumpWriter

    network = Network.from_file(DBC_DEFAULT)
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "load.log"
        sender = subprocess.Popen([sys.executable, "-c", SENDER, str(per_tick), str(seconds), GROUP],
                                  stdout=subprocess.PIPE, text=True)
        with RealtimeRun(network, [BenchEcu("load")], python_can_connect("udp_multicast", GROUP), record=True) as run, \
                CandumpWriter(log) as writer:
            run.add_listener(writer)
            run.run(seconds + 3.0)
        sent = int(sender.communicate(timeout=30)[0])
        payloads = [int.from_bytes(bytes.fromhex(line.split("#")[1]), "little")
                    for line in log.read_text().splitlines() if line.split()[2].startswith("6")]
    return {"offered_frames_per_s": per_tick * 100, "seconds": seconds, "sent": sent, "logged": len(payloads),
            "lost": sent - len(set(payloads)), "in_order": payloads == sorted(payloads)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0)
    parser.add_argument("--runs", type=int, default=3, help="six-process runs (default 3)")
    parser.add_argument("--load-seconds", type=float, default=30.0)
    args = parser.parse_args()
    if os.environ.get("HIL_BENCH_NETNS") != "1":
        env = {**os.environ, "HIL_BENCH_NETNS": "1"}
        sys.exit(subprocess.call(["unshare", "-n", "sh", "-c", NETNS, "sh", sys.executable, *sys.argv], env=env))
    started = time.strftime("%Y-%m-%d")
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    ls = lockstep_reference(args.seconds)
    runs = []
    for i in range(args.runs):
        runs.append(cycle_processes(args.seconds, ls))
        print(f"processes, run {i + 1}:", runs[-1], flush=True)
    load = recorder_load(args.load_seconds)
    print("recorder load:", load, flush=True)
    print(json.dumps({"date": started, "uptime": Path("/proc/loadavg").read_text().split()[:3], "runs": runs,
                      "criteria": criteria(runs), "recorder_load": load}))


if __name__ == "__main__":
    main()
