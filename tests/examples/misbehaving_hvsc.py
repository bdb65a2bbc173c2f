"""examples/foreign_hvsc made to misbehave, for the DUT tests: ``--misbehave MODE`` breaks every
HVSC_EngineCmd and HVSC_BrakeCmd frame it sends (HVSC_Status stays right).

Modes: ``crc`` (a wrong CRC), ``counter`` (the alive counter stuck), ``dlc`` (7 bytes, not 8),
``range`` (EngineTorqueReq 3200 N·m, outside the DBC's ±3000, CRC valid); ``die=S``: right frames until
the bench's run time S (its tick S / 10 ms), then SIGKILL: no word to anybody; ``late=S``: from run time
S on, every tenth tick stalls :data:`STALL_S` before it sends, so its frames come late, in bursts;
``babble=S``: right frames, and from run time S on :data:`FLOOD` frames of id 0x000 (not in the DBC) a tick.
"""

import importlib.util
import os
import signal
import sys
import time
from pathlib import Path

import can

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("foreign_hvsc", ROOT / "examples" / "foreign_hvsc" / "hvsc.py")
hvsc = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hvsc)
COMMANDS = {"HVSC_EngineCmd", "HVSC_BrakeCmd"}
#: ``late=S``: how long every tenth tick stalls (s), more than the commands' 30 ms timeout
STALL_S = 0.08
#: ``babble=S``: flood frames sent a tick (10 ms) beside each HVSC_EngineCmd: 1000 a second
FLOOD = 10


flood: list = []  # babble=S: frames to send after the next one


def flooding(bus_factory):
    """``can.Bus`` whose ``send`` also sends what ``flood`` holds, after the frame."""
    def make(*args, **kwargs):
        bus = bus_factory(*args, **kwargs)
        send = bus.send

        def send_then_flood(msg, timeout=None):
            send(msg, timeout)
            while flood:
                send(flood.pop(), timeout)
        bus.send = send_then_flood
        return bus
    return make


def broken_frame(mode: str):
    good = hvsc.Tx.frame
    sent = {"HVSC_EngineCmd": 0}

    def frame(self):
        if mode.startswith("babble="):
            msg = good(self)
            if self.msg.name == "HVSC_EngineCmd":
                sent["HVSC_EngineCmd"] += 1
                if sent["HVSC_EngineCmd"] > round(float(mode[7:]) / 0.01):
                    flood.extend(can.Message(arbitration_id=0, data=bytes(8), is_extended_id=False)
                                 for _ in range(FLOOD))
            return msg
        if mode.startswith(("die=", "late=")):
            if self.msg.name == "HVSC_EngineCmd":
                sent["HVSC_EngineCmd"] += 1  # one a tick, from the bench's tick 0
                n, from_tick = sent["HVSC_EngineCmd"], round(float(mode.partition("=")[2]) / 0.01)
                if n > from_tick and mode.startswith("die="):
                    os.kill(os.getpid(), signal.SIGKILL)
                if n > from_tick and n % 10 == 0:
                    time.sleep(STALL_S)  # the schedule then catches up: the next frames go out at once
            return good(self)
        if self.msg.name not in COMMANDS:
            return good(self)
        if mode == "counter":
            self.counter = 5  # every frame the same counter
        msg = good(self)
        data = msg.data
        if mode == "crc":
            data[7] ^= 0x5A
        elif mode == "dlc":
            msg.data, msg.dlc = data[:7], 7
        elif mode == "range" and self.msg.name == "HVSC_EngineCmd":
            data[0:2] = (32000).to_bytes(2, "little", signed=True)  # 3200.0 N·m at 0.1 N·m/bit
            data[7] = hvsc.crc8_j1850(data[:7])
        return msg
    return frame


if __name__ == "__main__":
    args = sys.argv[1:]
    i = args.index("--misbehave")
    mode = args[i + 1]
    del args[i:i + 2]
    hvsc.Tx.frame = broken_frame(mode)
    hvsc.can.Bus = flooding(hvsc.can.Bus)
    sys.exit(hvsc.main(args))
