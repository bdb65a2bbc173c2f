"""``hil ecu NODE``: one ECU of a vehicle alone in this process, in real time, on any python-can bus
(:mod:`hil.runtime.ecu_process` runs it).

It opens its bus, prints ``READY``, waits for the BENCH node's start frame
(BENCH_Control, RunState = Run) and then runs for ``--duration`` seconds, or
until the bus goes silent for it (none of the frames it receives for
``BENCH_SILENT_S``: the bench and its ECUs have stopped), or SIGTERM/SIGINT.
As it stops it sends one ``NODE_Leave`` frame (:mod:`hil.node_leave`): the reason (SIGTERM, SIGINT,
the end of its run) and its run time, which the bench's DUT verdict shows beside its silence.
``--report FILE`` then writes its history, receive statistics and timing as JSON.
``--fault``/``--scenario`` give the faults acting at its node (a message it sends, a
node fault naming it, babble); it wraps its endpoint with them, their times counted
from the bench's tick 0. The report then has the frames each affected
(``faults_affected``), and the DUT's report its status changes (``status_changes``).
"""

from __future__ import annotations

import json
import sys

from hil.cli.common import print_json
from hil.paths import DBC_DEFAULT
from hil.runtime.ecu_process import BENCH_SILENT_S, EcuRun, run_ecu



def add_subparser(sub) -> None:
    p = sub.add_parser("ecu", help="run one ECU of a vehicle as its own real-time process",
                       description="One ECU of a vehicle alone in this process, in real time: it prints READY, "
                                   "waits for the bench's BENCH_Control start frame, runs, and stops with the "
                                   "bench (when nothing it receives arrives for 1 s) or on SIGTERM.")
    p.add_argument("node", metavar="NODE", help="DBC node: DRIVER, HVSC, ECM, MCU, GCU, BMS, TCM, VDS")
    p.add_argument("--vehicle", required=True, metavar="NAME", help="the vehicle whose ECU this is (see `hil list`)")
    p.add_argument("--cycle", default="udds", metavar="C",
                   help="the cycle the bench runs: udds, hwfet, us06 or a CSV path (default udds); the driver "
                        "follows it, the gearbox takes its shift schedule")
    p.add_argument("--bus", default="udp_multicast", metavar="INTERFACE",
                   help="python-can interface: udp_multicast (default), socketcan, or hardware")
    p.add_argument("--channel", default=None, metavar="CH",
                   help="bus channel (default: vcan0 for socketcan, 239.74.163.2 for udp_multicast)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="run at most S seconds (default: the cycle's length)")
    p.add_argument("--set", dest="overrides", action="append", metavar="KEY.PATH=VALUE",
                   help="override a vehicle-file value, as for the bench (repeatable)")
    p.add_argument("--dbc", default=str(DBC_DEFAULT), metavar="FILE", help="network definition")
    p.add_argument("--report", default=None, metavar="FILE.json",
                   help="write history, receive statistics and timing as JSON (default: the timing on stdout); "
                        "with it the caller judges the deadline misses, without it unexplained ones exit 1")
    p.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help="inject a fault acting at NODE (a message it sends, busoff:NODE, babble), as for `hil run`; "
                        "times from the bench's start; repeatable")
    p.add_argument("--scenario", action="append", default=[], metavar="FILE",
                   help="a YAML scenario file whose faults all act at NODE; repeatable")
    p.add_argument("--bench-silent", type=float, default=BENCH_SILENT_S, metavar="S",
                   help=f"take the bench for stopped after S s without a frame this ECU receives (default "
                        f"{BENCH_SILENT_S:g}; 0: never, the run ends at --duration or SIGTERM). The bench's own "
                        "children get 0 in a run with faults: a fault may silence their inputs longer")
    p.add_argument("--no-stall-monitor", action="store_true",
                   help="run no stall canaries (the bench runs them for its children); then every deadline "
                        "miss counts as unexplained")
    p.set_defaults(func=_do_ecu)


def _do_ecu(args) -> int:
    spec = EcuRun(args.vehicle, args.node, args.cycle, tuple(args.overrides or ()), args.dbc, args.bus, args.channel,
                  args.duration, tuple(args.fault), tuple(args.scenario), args.bench_silent,
                  not args.no_stall_monitor)
    report, started = run_ecu(spec)
    if args.report:
        with open(args.report, "w") as f:
            json.dump(report, f)
        sys.stdout.flush()
        return 0
    print_json(report["timing"])
    sys.stdout.flush()
    return unexplained_misses_status(report["timing"]) if started else 0


def unexplained_misses_status(timing: dict) -> int:
    """1 (after one ``hil: error:`` line) for deadline misses no machine stall explains; explained ones pass."""
    unexplained = timing.get("deadline_misses_unexplained", 0)
    if not unexplained:
        return 0
    explained = timing.get("deadline_misses", 0) - unexplained
    print(f"hil: error: {unexplained} deadline miss(es) no machine stall explains "
          f"({explained} explained; stall monitor: {timing.get('stall_monitor')})", file=sys.stderr)
    return 1
