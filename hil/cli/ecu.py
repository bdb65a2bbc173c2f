"""``hil ecu NODE``: one ECU of a vehicle alone in this process, in real time, on any python-can bus.

It opens its bus, prints ``READY``, waits for the BENCH node's start frame
(BENCH_Control, RunState = Run) and then runs for ``--duration`` seconds;
``--report FILE`` writes its history, receive statistics and timing as JSON.
"""

from __future__ import annotations

import json
import sys

from hil.cli.common import print_json
from hil.cycles import load_cycle
from hil.errors import HilError
from hil.network import Network
from hil.overrides import parse_overrides
from hil.paths import DBC_DEFAULT
from hil.processes import child_report, wait_for_start
from hil.runner import python_can_connect
from hil.runtime.realtime import RealtimeRun
from hil.vehicles import load_vehicle

DEFAULT_CHANNELS = {"socketcan": "vcan0", "udp_multicast": "239.74.163.2"}


def add_subparser(sub) -> None:
    p = sub.add_parser("ecu", help="run one ECU of a vehicle as its own real-time process")
    p.add_argument("node", metavar="NODE", help="DBC node: DRIVER, HVSC, ECM, MCU, GCU, BMS, TCM, VDS")
    p.add_argument("--vehicle", required=True, metavar="NAME")
    p.add_argument("--cycle", default="udds", metavar="C")
    p.add_argument("--bus", default="udp_multicast", metavar="INTERFACE")
    p.add_argument("--channel", default=None, metavar="CH")
    p.add_argument("--duration", type=float, default=None, metavar="S")
    p.add_argument("--set", dest="overrides", action="append", metavar="KEY.PATH=VALUE")
    p.add_argument("--dbc", default=str(DBC_DEFAULT), metavar="FILE")
    p.add_argument("--report", default=None, metavar="FILE.json", help="write history, statistics and timing")
    p.set_defaults(func=_do_ecu)


def _do_ecu(args) -> int:
    vehicle = load_vehicle(args.vehicle, parse_overrides(args.overrides))
    network = Network.from_file(args.dbc)
    cycle = load_cycle(args.cycle)
    ecus = {e.node: e for e in vehicle.build_ecus(cycle)}
    if args.node not in ecus:
        raise HilError(f"vehicle {vehicle.name} has no ECU {args.node!r} (its nodes: {', '.join(ecus)})")
    duration = min(args.duration or cycle.duration_s, cycle.duration_s)
    connect = python_can_connect(args.bus, args.channel or DEFAULT_CHANNELS.get(args.bus, "hil"))
    start_bus = connect("START", frozenset({network.message("BENCH_Control").frame_id}))
    with RealtimeRun(network, [ecus[args.node]], connect) as run:
        print("READY", flush=True)
        try:
            t0 = wait_for_start(start_bus, network, run.clock)
        finally:
            start_bus.shutdown()
        run.run(duration, t0_ns=t0)
        report = child_report(run)
    if args.report:
        with open(args.report, "w") as f:
            json.dump(report, f)
    else:
        print_json(report["timing"])
    sys.stdout.flush()
    return 0
