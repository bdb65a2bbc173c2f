"""``hil gateway``: a fault gateway between the bench's bus and a device's (:mod:`hil.runtime.gateway`)."""

from __future__ import annotations

import sys
from types import SimpleNamespace

from hil.buses.channels import UDP_MULTICAST, same_bus
from hil.cli.common import print_json, print_mapping
from hil.buses.channels import DEFAULT_CHANNELS
from hil.runtime.ecu_process import stop_on_signals
from hil.cycles import check_duration, load_cycle
from hil.diag import vehicle_inputs
from hil.errors import HilError
from hil.faults import fault_specs, kind_names
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.gateway import LOOPS_BACK, Gateway, Side
from hil.buses.connect import python_can_connect
from hil.runtime.schedule import tick_ns
from hil.vehicles import load_vehicle


def add_subparser(sub) -> None:
    p = sub.add_parser("gateway", help="bridge the bench's bus and a device's, injecting faults on the way",
                       description="A bridge process for a device the bench does not run (e.g. an outside HVSC, "
                                   "`hil run ... --processes --without HVSC`): it forwards every frame between the "
                                   "bench's bus and the device's, both ways, through the faults given. It prints "
                                   "READY, counts fault times from the bench's BENCH_Control start frame, stops "
                                   "when the bench goes silent for 1 s, after --duration or on SIGTERM, and then "
                                   "prints the faults block (the device seen on the bus only).")
    p.add_argument("--bus", default="udp_multicast", metavar="INTERFACE",
                   help="the bench's python-can interface (default udp_multicast)")
    p.add_argument("--channel", default=None, metavar="CH",
                   help="the bench's channel (default: vcan0 for socketcan, 239.74.163.2 for udp_multicast)")
    p.add_argument("--device-bus", default=None, metavar="INTERFACE", help="the device's interface (default --bus)")
    p.add_argument("--device-channel", required=True, metavar="CH",
                   help="the device's channel, another bus than the bench's (udp_multicast: GROUP:PORT, another "
                        "port; on Linux one port carries every group)")
    p.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help=f"a fault to inject on the way, as for `hil run` (kinds {kind_names()}); repeatable")
    p.add_argument("--scenario", action="append", default=[], metavar="FILE",
                   help="a YAML scenario file (`faults:` a list of specs); repeatable")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="stop S seconds after the bench's start (default: when the bench stops)")
    p.add_argument("--vehicle", default=None, metavar="NAME",
                   help="the vehicle whose HVSC the device stands for: its inputs name the DiagCodes "
                        "(default: the DBC's HVSC inputs)")
    p.add_argument("--dbc", default=str(DBC_DEFAULT), metavar="FILE", help="network definition")
    p.add_argument("--json", action="store_true", help="print the faults block and frame counts as JSON")
    p.set_defaults(func=_do_gateway)


def _do_gateway(args) -> int:
    network = Network.from_file(args.dbc)
    specs = fault_specs(args.fault, args.scenario, network)
    check_duration(args.duration, tick_ns([m.cycle_time_ns for m in network.messages if m.cycle_time_ns]))
    inputs = None if args.vehicle is None else vehicle_inputs(load_vehicle(args.vehicle), load_cycle("udds"))
    bench = (args.bus, args.channel or DEFAULT_CHANNELS.get(args.bus, "hil"))
    device = (args.device_bus or args.bus, args.device_channel)
    if same_bus(*bench, *device):
        why = " (udp_multicast: one port carries every group; give GROUP:PORT)" \
            if device[0] == UDP_MULTICAST and bench[1] != device[1] else ""
        raise HilError(f"the gateway's two sides are one bus, {':'.join(bench)} and {':'.join(device)}{why}: "
                       "it would forward every frame back onto its own bus")
    connects = [(name, python_can_connect(*bus), bus[0] in LOOPS_BACK)  # both checked before either opens
                for name, bus in (("bench", bench), ("device", device))]
    sides = []
    try:
        for name, connect, loops_back in connects:
            sides.append(Side(name, connect(f"GATEWAY {name}", None), loops_back))
        gateway = Gateway(network, *sides, specs, inputs=inputs)
        print("READY", flush=True)
        watch = SimpleNamespace(signal=None)  # set by SIGTERM/SIGINT: the report is still printed
        with stop_on_signals(watch):
            reason = gateway.run(args.duration, until=lambda: watch.signal is not None)
    finally:
        for side in sides:
            side.bus.shutdown()
    report = gateway.report()
    if args.json:
        print_json(report)
    else:
        print(f"gateway {':'.join(bench)} <-> {':'.join(device)} ({report['scheduler']}): {reason}")
        print_mapping("frames", report["frames"])
        for entry in report["faults"]:
            print_mapping(f"fault {entry['fault']}", {k: v for k, v in entry.items() if k != "fault"})
    sys.stdout.flush()
    return 0
