"""The fault gateway between two python-can virtual buses: both ways, faults from the bench's start, no echoes."""

import threading
import uuid

import can
import pytest

from hil.errors import HilError
from hil.faults import parse_fault
from hil.runtime.gateway import Gateway, Side

WAIT_S = 0.3  # how long a frame that should not come is waited for


class ManualClock:
    def __init__(self):
        self.t_ns = 5_000_000_000

    def now_ns(self):
        return self.t_ns


def frame(network, name, counter=0, **values):
    m = network.message(name)
    return can.Message(arbitration_id=m.frame_id, is_extended_id=m.is_extended_id,
                       data=m.codec.encode({**m.start_values, **values}, counter))


@pytest.fixture
def rig(network):
    """A gateway (its bench side hearing its own frames, as udp_multicast does), a bench peer, a device peer."""
    a, b = f"bench-{uuid.uuid4()}", f"device-{uuid.uuid4()}"
    buses = {"gw_bench": can.Bus(interface="virtual", channel=a, receive_own_messages=True),
             "gw_device": can.Bus(interface="virtual", channel=b),
             "bench": can.Bus(interface="virtual", channel=a), "device": can.Bus(interface="virtual", channel=b)}
    clock = ManualClock()
    gateway = Gateway(network, Side("bench", buses["gw_bench"], True), Side("device", buses["gw_device"], False),
                      [parse_fault("drop:ECM_Status@0.3s+0.2s", network)], clock=clock,
                      inputs=["DRIVER_Pedals", "ECM_Limits", "ECM_Status"])
    done = threading.Event()
    runner = threading.Thread(target=lambda: gateway.run(until=done.is_set))
    runner.start()
    yield gateway, clock, buses
    done.set()
    runner.join()
    for bus in buses.values():
        bus.shutdown()


def test_frames_cross_both_ways_and_the_faults_count_from_the_benchs_start(rig, network):
    gateway, clock, buses = rig
    bench, device = buses["bench"], buses["device"]
    ecm = frame(network, "ECM_Status")
    bench.send(ecm)  # before the start: no fault is due, whatever the clock says
    assert device.recv(2.0).arbitration_id == ecm.arbitration_id
    bench.send(frame(network, "BENCH_Control", RunState=1, ElapsedTime=0.0))  # tick 0 now
    assert device.recv(2.0).arbitration_id == network.message("BENCH_Control").frame_id
    t0 = clock.t_ns
    arrived = []
    for k in range(8):
        clock.t_ns = t0 + k * 100_000_000
        bench.send(frame(network, "ECM_Status", counter=k))
        arrived.append(device.recv(WAIT_S) is not None)
    assert arrived == [True, True, True, False, False, True, True, True]  # dropped in [0.3 s, 0.5 s)
    clock.t_ns = t0 + 350_000_000
    device.send(frame(network, "HVSC_Status", HvscState=3, DiagCode=0x1003))
    back = bench.recv(2.0)
    assert back is not None and back.arbitration_id == network.message("HVSC_Status").frame_id
    assert device.recv(WAIT_S) is None  # the gateway heard its own frame on the bench's bus and skipped it
    report = gateway.report()
    [entry] = report["faults"]
    assert entry["frames_affected"] == 2 and entry["detected_ms"] == pytest.approx(50.0)
    assert entry["diag"] == "timeout ECM_Status" and entry["state"] == "SafeState"
    assert report["frames"]["bench"]["echoes_skipped"] == 1 and report["frames"]["device"]["received"] == 1


class VanishingBus(can.BusABC):
    """A bus that fails at the first receive (an adapter pulled out)."""

    def __init__(self):
        super().__init__(channel="gone")

    def send(self, msg, timeout=None):
        pass

    def _recv_internal(self, timeout):
        raise can.CanOperationError("adapter gone")


def test_a_bus_that_fails_ends_the_gateway_with_one_clear_error(network):
    bench = can.Bus(interface="virtual", channel=f"bench-{uuid.uuid4()}")
    try:
        gateway = Gateway(network, Side("bench", bench, False), Side("device", VanishingBus(), False), [])
        with pytest.raises(HilError, match="the device bus failed: adapter gone"):
            gateway.run(start_timeout_s=5.0)
    finally:
        bench.shutdown()


def test_no_start_frame_is_an_error(network):
    buses = [can.Bus(interface="virtual", channel=f"{side}-{uuid.uuid4()}") for side in ("bench", "device")]
    try:
        gateway = Gateway(network, Side("bench", buses[0], False), Side("device", buses[1], False), [])
        with pytest.raises(HilError, match="no BENCH_Control start frame on the bench's bus within 0.2 s"):
            gateway.run(start_timeout_s=0.2)
    finally:
        for bus in buses:
            bus.shutdown()
