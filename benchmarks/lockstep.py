"""Benchmark: one vehicle over one cycle in lockstep vs a naive python-can + cantools frame stack.

Bench: ``run_lockstep(vehicle, cycle, network)`` (physics, E2E counter/CRC, history),
timed with ``perf_counter`` around the whole call. Naive: the same frame schedule
(same messages, same order per tick, same ticks; built from the vehicle's ECUs, i.e.
``vehicle.build_ecus(cycle)`` plus the BENCH node if the DBC has ``BENCH_Control``,
their periods, their ``tx`` order, the DBC cycle times and the nodes' phases
(``network.phases``, :mod:`hil.phases`), and checked against the bench's frame count) carried, with no physics, over python-can ``virtual`` buses: per
message one channel, one sending bus and one receiving bus per vehicle node the DBC
lists as a receiver; per frame ``encode_message`` (strict) + ``can.Message`` + send,
per receiver ``recv`` + ``decode_message``. Medians of ``--runs`` runs each; the last
line is one JSON object.

    .venv/bin/python benchmarks/lockstep.py [--vehicle NAME] [--cycle C] [--runs N]
        [--receivers dbc|ecu] [--check-order] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import json
import platform
import pstats
import statistics
import sys
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import can
import cantools

from hil.runtime.bench_control import BenchEcu
from hil.cycles import Cycle, load_cycle
from hil.ecu import Ecu
from hil.errors import HilError
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.runner import run_lockstep
from hil.runtime.lockstep import LockstepRun
from hil.runtime.schedule import every_ticks, tick_ns, to_ns
from hil.vehicles import Vehicle, load_vehicle

DEFAULT_VEHICLE, DEFAULT_CYCLE = "glider", "udds"

#: how ``--profile`` groups functions by own time: (layer, test on (file, function))
LAYERS: list[tuple[str, Callable[[str, str], bool]]] = [
    ("codec encode (generated)", lambda p, f: p.startswith("<codec") and f == "encode"),
    ("codec decode (generated)", lambda p, f: p.startswith("<codec") and f == "decode"),
    ("EcuHost.step/receive (hil/ecu.py)", lambda p, f: p.endswith("hil/ecu.py")),
    ("can.Message construction", lambda p, f: p.endswith("can/message.py")),
    ("LockstepBus/Channel (hil/buses)", lambda p, f: "hil/buses/" in p),
    ("ECU models (ecus/)", lambda p, f: "/ecus/" in p),
    ("runtime loop (hil/runtime)", lambda p, f: "hil/runtime/" in p),
    ("history recording (hil/results.py)", lambda p, f: p.endswith("hil/results.py")),
    ("builtins (round, dict.get, min, ...)", lambda p, f: p == "~"),
]

#: one tick's frames, in bus order, by message name
Tick = tuple[str, ...]


def bench_ecus(vehicle: Vehicle, network: Network, cycle: Cycle) -> list[Ecu]:
    """The ECUs ``run_lockstep`` builds, in its order (the vehicle's, then BENCH)."""
    ecus = list(vehicle.build_ecus(cycle))
    if "BENCH_Control" in network.by_name:
        ecus.append(BenchEcu(cycle.name))
    return ecus


def build_schedule(network: Network, ecus: Sequence[Ecu], duration_s: float) -> list[Tick]:
    """Per tick, the frames sent, in bus order, as the bench sends them (see :mod:`hil.phases`).

    Each ECU wakes at ``k * period + phase`` (its node's phase in ``network.phases``), so it is due at
    tick k when ``(k - phase_ticks) % every == 0`` and sends each ``tx`` message due from its phase on.
    A tick's due ECUs send by phase offset, then in run order; the last tick holds only the ECUs whose
    instant is not after ``duration_s``.
    """
    periods = [to_ns(e.period_s) for e in ecus] + [network.message(n).cycle_time_ns for e in ecus for n in e.tx]
    tick = tick_ns(periods)
    end_ns = to_ns(duration_s)
    plan = []
    for e in ecus:
        phase_ticks, offset_ns = divmod(network.phases.get(e.node, 0), tick)
        plan.append((offset_ns, phase_ticks, every_ticks(to_ns(e.period_s), tick),
                     [(n, every_ticks(network.message(n).cycle_time_ns, tick)) for n in e.tx]))
    plan.sort(key=lambda p: p[0])  # by offset; stable, so run order within one offset
    n_ticks = end_ns // tick + 1
    patterns: dict[Tick, Tick] = {}  # share equal ticks: a few patterns, not one tuple per tick
    out = []
    for k in range(n_ticks):
        row = tuple(n for offset_ns, phase_ticks, ecu_every, slots in plan
                    if (k - phase_ticks) % ecu_every == 0 and k * tick + offset_ns <= end_ns
                    for n, every in slots if (k - phase_ticks) % every == 0)
        out.append(patterns.setdefault(row, row))
    return out


def recorded_schedule(vehicle: Vehicle, network: Network, cycle: Cycle) -> list[str]:
    """Message names of every frame of one real run, in bus order (for ``--check-order``)."""
    run, names = LockstepRun(network, bench_ecus(vehicle, network, cycle)), list[str]()
    run.add_listener(lambda msg: names.append(network.by_id[msg.arbitration_id].name))
    run.run(cycle.duration_s)
    run.close()
    return names


def run_naive(db: Any, schedule: list[Tick], receivers: Mapping[str, Sequence[str]]) -> tuple[int, int]:
    """Carry ``schedule`` over python-can virtual buses, each frame to ``receivers[name]``.

    Returns ``(frames sent, frames received)``.
    """
    tag, buses, routes = uuid.uuid4().hex[:8], list[can.BusABC](), dict[str, tuple]()
    encode, decode = db.encode_message, db.decode_message
    sent = received = 0
    previous: Tick = ()  # frames sent last tick arrive now, like the lockstep bus
    try:
        for name in dict.fromkeys(n for row in schedule for n in row):
            msg = db.get_message_by_name(name)
            ends = [can.Bus(interface="virtual", channel=f"naive-{tag}-{name}", receive_own_messages=False)
                    for _ in range(1 + len(receivers.get(name, ())))]  # the sender, then one per receiver
            buses += ends
            values = {s.name: (s.raw_initial or 0) * s.scale + s.offset for s in msg.signals}
            routes[name] = (msg.frame_id, msg.is_extended_frame, values, ends[0], ends[1:])
        for row in [*schedule, ()]:  # the extra empty tick receives the last tick's frames
            for name in previous:
                for rx in routes[name][4]:
                    frame = rx.recv(timeout=0)
                    decode(frame.arbitration_id, frame.data)
                    received += 1
            for name in row:
                frame_id, extended, values, sender, _ = routes[name]
                sender.send(can.Message(arbitration_id=frame_id, is_extended_id=extended,
                                        data=encode(name, values)))
                sent += 1
            previous = row
    finally:
        for bus in buses:
            bus.shutdown()
    return sent, received


def timed(fn: Callable[[], Any], runs: int, label: str) -> tuple[float, list[Any]]:
    """Median wall time of ``runs`` calls of ``fn`` and their results."""
    walls, results = [], []
    for i in range(runs):
        start = time.perf_counter()
        results.append(fn())
        walls.append(time.perf_counter() - start)
        print(f"  {label} run {i + 1}/{runs}: {walls[-1]:.3f} s", flush=True)
    return statistics.median(walls), results


def profile_bench(vehicle: Vehicle, network: Network, cycle: Cycle, top: int = 20) -> None:
    """One bench run under cProfile; the top functions by own time."""
    profiler = cProfile.Profile()
    profiler.runcall(run_lockstep, vehicle, cycle, network)
    print(f"cProfile of one {vehicle.name} {cycle.name} lockstep run, top {top} by tottime:")
    stats = pstats.Stats(profiler, stream=sys.stdout).sort_stats("tottime")
    stats.print_stats(top)
    layers: dict[str, float] = {}
    for (path, _, func), (_, _, own, _, _) in stats.stats.items():  # type: ignore[attr-defined]
        layer = next((name for name, match in LAYERS if match(path, func)), "other")
        layers[layer] = layers.get(layer, 0.0) + own
    total = sum(layers.values())
    print("own time by layer (profiled; cProfile inflates many-call functions):")
    for name, own in sorted(layers.items(), key=lambda kv: -kv[1]):
        print(f"  {name:<40} {own:7.2f} s {100 * own / total:5.1f} %")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", default=DEFAULT_VEHICLE, metavar="NAME",
                        help=f"vehicle to run (see `hil list`; default {DEFAULT_VEHICLE})")
    parser.add_argument("--cycle", default=DEFAULT_CYCLE, metavar="C",
                        help=f"drive cycle (default {DEFAULT_CYCLE})")
    parser.add_argument("--runs", type=int, default=3, help="timed runs of each side (median is kept)")
    parser.add_argument("--profile", action="store_true", help="profile one bench run instead")
    parser.add_argument("--check-order", action="store_true",
                        help="also compare the schedule frame by frame with a recorded real run")
    parser.add_argument("--receivers", choices=("dbc", "ecu"), default="dbc",
                        help="naive receivers of a frame: the vehicle's nodes the DBC lists (default), "
                             "or only the ECUs that decode it, as the bench does")
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    try:
        vehicle, cycle = load_vehicle(args.vehicle), load_cycle(args.cycle)
    except HilError as exc:
        parser.error(str(exc))
    network = Network.from_file(DBC_DEFAULT)
    if args.profile:
        profile_bench(vehicle, network, cycle)
        return 0
    ecus = bench_ecus(vehicle, network, cycle)
    schedule = build_schedule(network, ecus, cycle.duration_s)
    n_sched = sum(len(row) for row in schedule)
    if args.check_order:
        same = recorded_schedule(vehicle, network, cycle) == [n for row in schedule for n in row]
        print(f"schedule vs recorded run, frame by frame: {'identical' if same else 'DIFFERENT'}")
        if not same:
            return 1

    print(f"bench: {vehicle.name} ({', '.join(e.node for e in ecus)}) over {cycle.name} "
          f"({cycle.duration_s:g} s simulated), {args.runs} runs", flush=True)
    bench_wall, results = timed(lambda: run_lockstep(vehicle, cycle, network), args.runs, "bench")
    frames, loop_wall = {r.timing["frames"] for r in results}, statistics.median(r.timing["wall_s"] for r in results)
    nodes = frozenset(e.node for e in ecus)
    ecu_rx = {n: [e.node for e in ecus if n in e.rx] for e in ecus for n in e.rx}
    dbc_rx = {m.name: sorted(m.receivers & nodes) for m in network.by_name.values()}
    db = cantools.database.load_file(str(DBC_DEFAULT))
    print(f"naive: python-can virtual + cantools, {len(schedule)} ticks, receivers per the "
          f"{args.receivers.upper()}, {args.runs} runs", flush=True)
    rx_map = dbc_rx if args.receivers == "dbc" else ecu_rx
    naive_wall, counts = timed(lambda: run_naive(db, schedule, rx_map), args.runs, "naive")
    sent, received = counts[0]

    bench_frames = frames.pop() if len(frames) == 1 else -1
    decodes = sum(len(ecu_rx.get(n, ())) for row in schedule for n in row)
    print(f"frames: bench timing['frames'] = {bench_frames}, naive sent = {sent} "
          f"(schedule {n_sched}); naive received+decoded = {received}, bench decodes = {decodes}")
    if not (bench_frames == sent == n_sched) or len(set(counts)) != 1:
        print("FRAME COUNT MISMATCH: the baseline does not carry the bench's schedule", file=sys.stderr)
        return 1
    rtf = cycle.duration_s / bench_wall
    print(f"bench median {bench_wall:.3f} s (runtime loop {loop_wall:.3f} s): {rtf:.1f}x real time, "
          f"{bench_wall / bench_frames * 1e6:.2f} us/frame")
    print(f"naive median {naive_wall:.3f} s: {cycle.duration_s / naive_wall:.1f}x real time, "
          f"{naive_wall / sent * 1e6:.2f} us/frame; naive/bench = {naive_wall / bench_wall:.2f}")
    print(json.dumps({"vehicle": vehicle.name, "cycle": cycle.name,
                      "frames": bench_frames, "realtime_factor": round(rtf, 1),
                      "naive_ratio": round(naive_wall / bench_wall, 2),
                      "bench_wall_s": round(bench_wall, 3), "naive_wall_s": round(naive_wall, 3),
                      "runs": args.runs, "python": platform.python_version(), "machine": platform.machine()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
