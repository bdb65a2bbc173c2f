"""``hil run NAME --cycle C``: one run of a vehicle on the lockstep bench."""

from __future__ import annotations

import sys

from hil.cli.common import add_vehicle_options, load, print_json, print_mapping, progress_factory
from hil.cycles import check_duration, load_cycle, truncate
from hil.errors import HilError
from hil.faults import fault_specs, kind_names
from hil.buses.channels import DEFAULT_CHANNELS
from hil.cli.ecu import unexplained_misses_status
from hil.dut import DUT_FAILURE, summary_lines
from hil.ecu import common_tick_ns
from hil.runtime.ecu_process import EcuRun
from hil.runtime.runner import run_direct, run_lockstep, run_processes, run_realtime
from hil.traces import check_log_path


def add_subparser(sub) -> None:
    p = sub.add_parser("run", help="run a vehicle over a drive cycle")
    add_vehicle_options(p)
    p.add_argument("--cycle", required=True, metavar="C", help="udds, hwfet, us06 or a CSV path")
    p.add_argument("--log", action="append", default=[], metavar="FILE",
                   help="write every frame; the format by suffix: .asc .blf .log (candump) .trc .mf4 .csv; "
                        "virtual time in lockstep, wall time in real time; repeatable")
    p.add_argument("--realtime", action="store_true", help="pace by the wall clock over a python-can bus")
    p.add_argument("--bus", default="virtual", metavar="INTERFACE",
                   help="python-can interface for --realtime: virtual, udp_multicast, socketcan, ...")
    p.add_argument("--channel", default=None, metavar="CH",
                   help="bus channel (default: vcan0 for socketcan, 239.74.163.2 for udp_multicast)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="stop after S seconds of the cycle")
    p.add_argument("--no-bus", action="store_true",
                   help="lockstep without frames: the same ECUs, values handed over directly (fast, for sweeps)")
    p.add_argument("--bitrate", type=int, default=None, metavar="BPS",
                   help="lockstep: time every frame on a modelled CAN bus of this bitrate (load, latency)")
    p.add_argument("--processes", action="store_true", help="with --realtime: every ECU its own process")
    p.add_argument("--no-stall-monitor", action="store_true",
                   help="with --realtime: run no stall canaries; then no deadline miss can be explained by a "
                        "machine stall, every miss counts as unexplained (and fails the run)")
    p.add_argument("--without", action="append", default=[], metavar="NODE",
                   help="with --processes: leave NODE to an outside process (e.g. HVSC)")
    p.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help="inject a fault: KIND:TARGET@START[+DURATION][,key=value], e.g. drop:ECM_Status@300s+1s; "
                        f"kinds {kind_names()} (docs/faults.md); "
                        "repeatable; --json gains `faults`; with --processes each ECU process injects those "
                        "acting at its node")
    p.add_argument("--scenario", action="append", default=[], metavar="FILE",
                   help="a YAML scenario file: `faults:` a list of fault specs; repeatable")
    p.add_argument("--outside-fault", action="append", default=[], metavar="SPEC",
                   help="with --without: a fault injected outside this bench (by a `hil gateway` in front of the "
                        "outside node, or `hil ecu NODE --fault`); the bench does not inject it, its DUT verdict "
                        "takes what it explains for expected; repeatable")
    p.set_defaults(func=_do_run)


def _do_run(args) -> int:
    for path in args.log:
        check_log_path(path)
    vehicle, network = load(args)
    cycle = load_cycle(args.cycle)
    check_duration(args.duration, common_tick_ns(network, vehicle.build_ecus(cycle)))
    if args.bitrate is not None and (args.bitrate <= 0 or args.realtime):
        raise HilError(f"--bitrate {args.bitrate}: expected a positive bit rate, for lockstep runs")
    if args.no_bus and args.realtime:
        raise HilError("--no-bus is a lockstep option: real-time runs go over a bus")
    if (args.processes or args.without) and not args.realtime:
        raise HilError("--processes and --without need --realtime")
    if args.no_stall_monitor and not args.realtime:
        raise HilError("--no-stall-monitor needs --realtime: lockstep has no deadlines to miss")
    faults = fault_specs(args.fault, args.scenario, network)
    outside_faults = fault_specs(args.outside_fault, [], network)
    if outside_faults and not args.without:
        raise HilError("--outside-fault names a fault injected outside the bench: it needs --without (the node "
                       "that runs outside)")
    if faults and args.no_bus:
        raise HilError("--fault and --scenario inject into the bus endpoints: not with --no-bus")
    if args.realtime:
        duration = min(args.duration or cycle.duration_s, cycle.duration_s)
        progress = progress_factory()(f"{vehicle.name} {cycle.name} (real time)", duration)
        channel = args.channel or DEFAULT_CHANNELS.get(args.bus, "hil")
        if args.processes:
            child = EcuRun(args.name, cycle=args.cycle, overrides=tuple(args.overrides or ()), dbc=args.dbc)
            result = run_processes(vehicle, cycle, network, args.bus, channel, duration, child,
                                   args.without, args.log, progress, stall_monitor=not args.no_stall_monitor,
                                   faults=faults, outside_faults=outside_faults)
        else:
            result = run_realtime(vehicle, cycle, network, args.bus, channel, duration, args.log, progress,
                                  faults=faults, stall_monitor=not args.no_stall_monitor)
    else:
        if args.duration is not None:
            cycle = truncate(cycle, args.duration)
        progress = progress_factory()(f"{vehicle.name} {cycle.name}", cycle.duration_s)
        if not args.no_bus:
            result = run_lockstep(vehicle, cycle, network, args.log, progress, args.bitrate, faults=faults)
        elif args.log or args.bitrate:
            raise HilError("--no-bus sends no frames: it cannot --log, model a --bitrate or inject a --fault")
        else:
            result = run_direct(vehicle, cycle, network, progress)
    if args.json:
        print_json(result.to_json())
    else:
        print(f"{result.vehicle} on {result.cycle} ({result.mode}): trace misses {result.trace_misses}")
        print_mapping("metrics", result.metrics)
        print_mapping("timing", result.timing)
        for entry in result.faults or []:
            print_mapping(f"fault {entry['fault']}", {k: v for k, v in entry.items() if k != "fault"})
        for note in result.notes:
            print(f"note: {note}")
    if result.timing.get("bus_overloaded"):
        bus = result.timing["bus_model"]
        print(f"hil: warning: the modelled bus at {bus['bitrate_bps']} bit/s is overloaded ({bus['bus_load_pct']:g} % "
              f"load): its frames queue without bound, {bus['frames_late']} of them late; a higher --bitrate "
              "carries them", file=sys.stderr)
    status = dut_status(result.dut, quiet=args.json)  # a failed DUT's code comes first
    if result.silent_nodes:
        print(f"hil: error: no frames from {', '.join(result.silent_nodes)} reached the bench "
              "(not started, or on another bus or channel); the results above lack them", file=sys.stderr)
        return status or 1
    if status:
        return status
    if result.mode == "realtime":
        return unexplained_misses_status(result.timing)
    return 0


def dut_status(dut: dict | None, quiet: bool = False) -> int:
    """``DUT_FAILURE`` (after one ``hil: error:`` line per failure) when the device under test failed,
    else 0; the verdict's summary on stderr first unless ``quiet`` (``--json`` has it all)."""
    if dut is None:
        return 0
    if not quiet:
        for line in summary_lines(dut):
            print(line, file=sys.stderr)
    for failure in dut["failures"]:
        print(f"hil: error: the device under test failed: {failure}", file=sys.stderr)
    return DUT_FAILURE if dut["failed"] else 0
