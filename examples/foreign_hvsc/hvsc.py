"""A foreign HVSC for the conventional car (conv-100kw): it knows only the DBC, python-can and cantools.

Every 10 ms it turns the latest DRIVER_Pedals and ECM_Limits into HVSC_EngineCmd and
HVSC_BrakeCmd, and every 100 ms it sends HVSC_Status. Every frame carries its alive
counter and SAE J1850 CRC-8; received frames with a bad length, CRC or a repeated
counter are ignored. It starts at the bench's first BENCH_Control with RunState = Run,
and stops when BENCH_Control has been silent for 1 s or after --duration seconds.
"""

import argparse
import sys
import time
from pathlib import Path

import can
import cantools

TICK_NS = 10_000_000                        # our task period: 10 ms
MASS_KG, MAX_DECEL_G, G = 1500.0, 0.9, 9.81  # full brake pedal = 0.9 g at the test mass
SILENCE_NS = 1_000_000_000                  # stop when BENCH_Control is silent this long
RUN = 1                                     # BENCH_Control.RunState "Run"


def crc8_j1850(data) -> int:
    """CRC-8/SAE-J1850: poly 0x1D, init 0xFF, xor-out 0xFF, no reflection."""
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


class Tx:
    """One message we send: its values, its alive counter, its E2E signals."""

    def __init__(self, db, name: str, values: dict) -> None:
        self.db, self.msg, self.values, self.counter = db, db.get_message_by_name(name), values, 0
        self.counter_sig = next(s.name for s in self.msg.signals if s.name.endswith("Counter"))
        self.crc_sig = next(s.name for s in self.msg.signals if s.name.endswith("CRC"))

    def frame(self) -> can.Message:
        values = {**self.values, self.counter_sig: self.counter, self.crc_sig: 0}
        data = bytearray(self.db.encode_message(self.msg.name, values, strict=False))
        data[7] = crc8_j1850(data[:7])      # the CRC covers bytes 0-6 and sits in byte 7
        self.counter = (self.counter + 1) % 16
        return can.Message(arbitration_id=self.msg.frame_id, is_extended_id=False, data=data)


class Rx:
    """The latest accepted values of the messages we read (DBC start values until the first frame)."""

    def __init__(self, db, names) -> None:
        self.db, self.latest, self.last_counter = db, {}, {}
        self.counter_sig = {}
        for name in names:
            m = db.get_message_by_name(name)
            self.latest[name] = {s.name: (s.raw_initial or 0) * s.scale + s.offset for s in m.signals}
            self.counter_sig[m.frame_id] = (name, next(s.name for s in m.signals if s.name.endswith("Counter")))
        self.accepted = self.rejected = 0

    def take(self, msg: can.Message | None) -> str | None:
        """Check and decode one frame; returns the message name if it was accepted."""
        if msg is None or msg.arbitration_id not in self.counter_sig or msg.is_extended_id:
            return None
        name, counter_sig = self.counter_sig[msg.arbitration_id]
        if len(msg.data) != 8 or crc8_j1850(msg.data[:7]) != msg.data[7]:
            self.rejected += 1
            return None
        values = self.db.decode_message(msg.arbitration_id, msg.data, decode_choices=False)
        if values[counter_sig] == self.last_counter.get(name):  # stale: the same frame again
            self.rejected += 1
            return None
        self.last_counter[name] = values[counter_sig]
        self.latest[name] = values
        self.accepted += 1
        return name


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dbc", default=str(Path(__file__).resolve().parents[2] / "dbc" / "powertrain.dbc"))
    p.add_argument("--bus", default="udp_multicast", help="python-can interface (udp_multicast, socketcan, ...)")
    p.add_argument("--channel", default="239.74.163.2", help="e.g. 239.74.163.2 (udp_multicast) or vcan0")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="stop S seconds after the start")
    p.add_argument("--start-timeout", type=float, default=120.0, metavar="S", help="give up waiting after S")
    args = p.parse_args(argv)

    db = cantools.database.load_file(args.dbc)
    rx = Rx(db, ["BENCH_Control", "DRIVER_Pedals", "ECM_Limits"])
    engine = Tx(db, "HVSC_EngineCmd", {"EngineTorqueReq": 0.0, "EngineSpeedReq": 0, "EngineOnReq": 1})
    brake = Tx(db, "HVSC_BrakeCmd", {"FrictionBrakeReq": 0.0, "BrakeLightReq": 0})
    status = Tx(db, "HVSC_Status", {"HvscState": 1, "DiagCode": 0})
    now = time.perf_counter_ns

    with can.Bus(interface=args.bus, channel=args.channel) as bus:
        print(f"hvsc: listening on {args.bus}:{args.channel}, waiting for BENCH_Control Run", file=sys.stderr)
        give_up = now() + int(args.start_timeout * 1e9)
        while True:                          # before the start we send nothing
            if now() > give_up:
                print("hvsc: no BENCH_Control Run frame, giving up", file=sys.stderr)
                return 1
            if rx.take(bus.recv(0.5)) == "BENCH_Control" and rx.latest["BENCH_Control"]["RunState"] == RUN:
                break
        seen = now()
        t0 = seen - round(rx.latest["BENCH_Control"]["ElapsedTime"] * 1e9)  # the bench's tick 0
        end = t0 + int(args.duration * 1e9) if args.duration else None
        k = sent = late_ticks = 0
        while True:
            deadline = t0 + k * TICK_NS      # absolute deadlines: sleep overshoot never accumulates
            remaining = deadline - now()
            if remaining > 0:
                time.sleep(remaining / 1e9)
            elif -remaining > TICK_NS // 2:
                late_ticks += 1              # ran late: run at once, the schedule does not shift
            while (msg := bus.recv(0.0)) is not None:   # every frame waiting
                if rx.take(msg) == "BENCH_Control":
                    seen = now()
            if now() - seen > SILENCE_NS or (end is not None and now() >= end):
                break
            pedals, limits = rx.latest["DRIVER_Pedals"], rx.latest["ECM_Limits"]
            engine.values["EngineTorqueReq"] = pedals["AccelPedalPos"] / 100.0 * limits["EngineTorqueMax"]
            brake.values["FrictionBrakeReq"] = pedals["BrakePedalPos"] / 100.0 * MAX_DECEL_G * G * MASS_KG
            brake.values["BrakeLightReq"] = 1 if pedals["BrakePedalPos"] > 0.0 else 0
            for tx in (engine, brake, status) if k % 10 == 0 else (engine, brake):
                bus.send(tx.frame())
                sent += 1
            k += 1
    print(f"hvsc: {k} ticks, {sent} frames sent, {rx.accepted} accepted, {rx.rejected} rejected, "
          f"{late_ticks} late ticks", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
