"""Where a process puts the bench's tick 0: at the start frame's kernel receive stamp, not at its reading."""

from __future__ import annotations

import time

import can

from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.bench_control import RUN
from hil.runtime.clock import WallClock
from hil.runtime.processes import MAX_STAMP_AGE_NS, received_ns, wait_for_start


def start_frame(network: Network, elapsed_s: float, timestamp: float) -> can.Message:
    control = network.message("BENCH_Control")
    data = control.codec.encode({"RunState": RUN, "CycleId": 0, "ElapsedTime": elapsed_s, "ScenarioStep": 0}, 0)
    return can.Message(arbitration_id=control.frame_id, data=data, is_extended_id=False, timestamp=timestamp)


def test_a_fresh_kernel_stamp_dates_the_frame_a_stale_or_foreign_one_does_not():
    now = 5_000_000_000
    stamped = can.Message(timestamp=time.time() - 0.003)             # read 3 ms after it arrived
    assert now - 3_500_000 < received_ns(stamped, now) <= now - 3_000_000
    assert received_ns(can.Message(timestamp=time.time() - 2 * MAX_STAMP_AGE_NS / 1e9), now) == now
    assert received_ns(can.Message(timestamp=12.5), now) == now      # not the epoch clock (a replay)
    assert received_ns(can.Message(timestamp=time.time() + 1.0), now) == now


class _OneFrame:
    """A bus that has one frame waiting, already stamped by the kernel on arrival."""

    def __init__(self, msg: can.Message) -> None:
        self.msg = msg

    def recv(self, timeout: float | None = None) -> can.Message:
        return self.msg


def test_every_process_waiting_for_one_start_frame_gets_the_same_tick_0():
    """Two processes reading the same start frame 4 ms apart put tick 0 at the same instant: its
    arrival, less the ElapsedTime it carries."""
    network = Network.from_file(DBC_DEFAULT)
    msg = start_frame(network, 0.2, time.time() - 0.001)
    clock = WallClock()
    read_early = clock.now_ns()
    early = wait_for_start(_OneFrame(msg), network, clock, timeout_s=1.0)
    time.sleep(0.004)
    late = wait_for_start(_OneFrame(msg), network, clock, timeout_s=1.0)
    assert abs(late - early) < 500_000
    assert abs(early - (read_early - 1_000_000 - 200_000_000)) < 500_000
