"""``hil replay TRACE --dut hvsc``: play a recording into our HVSC and report what changed.

The vehicle (``--vehicle``, else the trace's header) gives the HVSC, built as
in a run, with ``--set`` overrides; the recorded frames of every other node
are played into it and what it sends is compared, frame by frame, with what
the HVSC sent in the recording. What it sends is also taken as the plant
would take it (:func:`hil.supervision.command_judges`: the plant ECUs' command
supervision without their models), for the DUT verdict (``verdict``, :mod:`hil.dut`).
Exit 0 when every signal is within ``--tolerance`` and no frame is missing or
extra, 1 otherwise, 3 when the DUT failed (before 1), 2 for bad input.
"""

from __future__ import annotations

import math

from hil.cli.common import print_json, real_time_factor, warn_backsteps
from hil.cli.run import dut_status
from hil.cycles import load_cycle
from hil.dut import summary_lines, verdict
from hil.errors import HilError
from hil.network import Network
from hil.overrides import parse_overrides
from hil.paths import DBC_DEFAULT
from hil.supervision import command_judges
from hil.traces import open_reader
from hil.traces.compare import compare, first_divergence, percentiles_ms
from hil.traces.replay import replay, split_trace
from hil.vehicles import load_vehicle

DUTS = {"hvsc": "HVSC"}
EXIT_DIFFERENT = 1


def add_subparser(sub) -> None:
    p = sub.add_parser("replay", help="replay a trace into the HVSC and compare its outputs with the recording")
    p.add_argument("trace", metavar="TRACE", help="a trace of a run (.asc .blf .log .trc .mf4 .csv)")
    p.add_argument("--dut", default="hvsc", choices=sorted(DUTS), help="the device under test")
    p.add_argument("--vehicle", default=None, metavar="NAME", help="whose HVSC (default: the trace's header)")
    p.add_argument("--cycle", default=None, metavar="C", help="the cycle the ECUs are built for (default: header)")
    p.add_argument("--set", dest="overrides", action="append", metavar="KEY.PATH=VALUE",
                   help="override a vehicle-file value, e.g. a calibration (repeatable)")
    p.add_argument("--speed", default="max", metavar="1.0|max", help="real-time factor, or max (no pacing)")
    p.add_argument("--tolerance", type=float, default=0.0, metavar="ABS",
                   help="largest absolute difference per signal that still counts as equal")
    p.add_argument("--dbc", default=str(DBC_DEFAULT), metavar="FILE", help="network definition")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    p.set_defaults(func=_do_replay)



def _do_replay(args) -> int:
    speed = real_time_factor(args.speed)
    if not 0.0 <= args.tolerance < math.inf:  # nan and inf too: every difference would pass
        raise HilError(f"--tolerance {args.tolerance:g}: expected a finite number >= 0")
    network = Network.from_file(args.dbc)
    reader = open_reader(args.trace)
    frames = list(reader)
    warn_backsteps(reader)
    header = reader.header
    name = args.vehicle or (header.vehicle if header else None)
    if not name:
        raise HilError(f"{args.trace}: the trace does not name its vehicle; give --vehicle NAME")
    vehicle = load_vehicle(name, parse_overrides(args.overrides))
    cycle = load_cycle(args.cycle or (header.cycle if header and header.cycle else "udds"))
    node = DUTS[args.dut]
    ecu = next((e for e in vehicle.build_ecus(cycle) if e.node == node), None)
    if ecu is None:
        raise HilError(f"vehicle {vehicle.name} has no {node} ECU")
    split = split_trace(frames, network, node)
    if not split.reference:
        raise HilError(f"{args.trace}: no {node} frames in the trace, nothing to compare with")
    plant = [e for e in vehicle.build_ecus(cycle) if e.node != node]
    run = replay(ecu, network, split, speed, command_judges(plant, node, network))
    report = compare(network, split.reference, run.outputs, args.tolerance)
    first = first_divergence(report)
    bad_counts = [m for m in report if m.missing or m.extra]
    result = {
        "trace": args.trace, "dut": node, "vehicle": vehicle.name, "overrides": args.overrides or [],
        "speed": args.speed, "duration_s": round(run.duration_s, 3),
        "frames_played": len(split.stimulus), "unknown_ids": split.unknown,
        "not_played": dict(split.not_data),
        "messages": {m.message: {"recorded": m.recorded, "replayed": m.replayed, "missing": m.missing,
                                 "extra": m.extra,
                                 "signals": {s.signal: {"max_abs_error": s.max_abs_error,
                                                        "first_divergence_s": s.first_divergence_s}
                                             for s in m.signals}} for m in report},
        "first_divergence": None if first is None else {
            "signal": first.name, "t_s": first.first_divergence_s, "recorded": first.recorded,
            "replayed": first.replayed},
        "differences": sum(s.first_divergence_s is not None for m in report for s in m.signals) + len(bad_counts),
        "verdict": verdict(network, [node], run.rx_reports, run.reactions),
    }
    if speed is not None:
        result["timing"] = {"wall_s": round(run.wall_s, 3), "frame_error": percentiles_ms(run.frame_errors_ns),
                            "scheduler": run.scheduler}
    if args.json:
        print_json(result)
    else:
        _print(result, report)
    return dut_status(result["verdict"], quiet=True) or (EXIT_DIFFERENT if result["differences"] else 0)


def _print(result: dict, report) -> None:
    print(f"replay of {result['trace']} into the {result['dut']} of {result['vehicle']}"
          f"{' (' + ', '.join(result['overrides']) + ')' if result['overrides'] else ''}: "
          f"{result['duration_s']:g} s, {result['frames_played']} frames played, speed {result['speed']}")
    if result["unknown_ids"]:
        print(f"hil: warning: {result['unknown_ids']} frames with ids not in the DBC, not played")
    for kind, n in sorted(result["not_played"].items()):
        print(f"  {n} {kind}(s) in the trace, not played")
    width = max(len(s.name) for m in report for s in m.signals)
    print(f"  {'signal':<{width}}  {'max abs error':>13}  {'first divergence':>16}")
    for m in report:
        for s in m.signals:
            first = "-" if s.first_divergence_s is None else f"{s.first_divergence_s:.3f} s"
            print(f"  {s.name:<{width}}  {s.max_abs_error:>13.6g}  {first:>16}")
        if m.missing or m.extra:
            print(f"  {m.message}: {m.recorded} frames recorded, {m.replayed} replayed "
                  f"({m.missing} missing, {m.extra} extra)")
    if "timing" in result:
        t = result["timing"]
        e = t["frame_error"]
        print(f"  timing: wall {t['wall_s']:g} s; frame error p50 {e.get('p50_ms', 0):g} ms, "
              f"p99 {e.get('p99_ms', 0):g} ms, max {e.get('max_ms', 0):g} ms ({t['scheduler']})")
    for line in summary_lines(result["verdict"]):
        print(f"  {line}")
    first = result["first_divergence"]
    if first is None and not result["differences"]:
        print("no differences")
    elif first is not None:
        print(f"first divergence: {first['signal']} at t = {first['t_s']:.3f} s "
              f"(recorded {first['recorded']:.6g}, replayed {first['replayed']:.6g}); "
              f"{result['differences']} differences")
    else:
        print(f"{result['differences']} messages with missing or extra frames")
