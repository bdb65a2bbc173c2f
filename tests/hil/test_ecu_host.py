"""hil.ecu.EcuHost: packs, counts and CRCs what an ECU sends; checks and decodes what it receives."""

from __future__ import annotations

import can
import pytest

from hil.buses.lockstep import LockstepChannel
from hil.runtime.clock import VirtualClock
from hil.codec import CRC_MISMATCH
from hil.ecu import EcuHost

TICK_NS = 10_000_000


class FakeDriver:
    node = "DRIVER"
    period_s = 0.01
    tx = {"DRIVER_Pedals": ("AccelPedalPos", "BrakePedalPos", "PedalValid")}
    rx = {"VDS_Status": ("VehicleSpeed",)}

    def __init__(self):
        self.seen = []

    def step(self, t_s, rx):
        self.seen.append((t_s, dict(rx["VDS_Status"])))
        return {"DRIVER_Pedals": {"AccelPedalPos": 12.5, "BrakePedalPos": 0.0, "PedalValid": 1}}


@pytest.fixture
def channel():
    return LockstepChannel(VirtualClock())


@pytest.fixture
def host(network, channel):
    h = EcuHost(FakeDriver(), network, channel.connect, TICK_NS)
    yield h
    h.bus.shutdown()


@pytest.fixture
def vds(channel):
    """A VDS endpoint that sends VDS_Status frames and hears everything."""
    bus = channel.connect("VDS", None)
    yield bus
    bus.shutdown()


def _vds_frame(network, counter, speed=42.0, corrupt=False):
    msg = network.message("VDS_Status")
    data = bytearray(msg.codec.encode({"VehicleSpeed": speed}, counter))
    if corrupt:
        data[1] ^= 0x10
    return can.Message(arbitration_id=msg.frame_id, data=data, is_extended_id=False)


def _feed(host, vds, channel, frames):
    for f in frames:
        vds.send(f)
    channel.deliver()
    host.receive(host.bus.drain())


def test_rx_state_starts_at_dbc_start_values(host, network):
    assert host.rx_state == {"VDS_Status": dict(network.message("VDS_Status").start_values)}
    assert host.rx_state["VDS_Status"]["VehicleSpeed"] == 0.0
    assert host.rx_ids == frozenset({network.message("VDS_Status").frame_id})


def test_counters_increment_mod_16(host, vds, channel, network):
    pedals = network.message("DRIVER_Pedals")
    for k in range(40):
        host.step(k, k * TICK_NS / 1e9)
    channel.deliver()
    frames = vds.drain()
    assert len(frames) == 40
    counters = []
    for f in frames:
        assert f.arbitration_id == pedals.frame_id and not f.is_extended_id
        out = {}
        counters.append(pedals.codec.decode(bytes(f.data), out))
        assert out["AccelPedalPos"] == pytest.approx(12.5)
    assert counters == [k % 16 for k in range(40)]


def test_ecu_step_receives_rx_state(host, vds, channel, network):
    _feed(host, vds, channel, [_vds_frame(network, 0, speed=33.3)])
    host.step(0, 0.0)
    assert host.ecu.seen[-1] == (0.0, {**network.message("VDS_Status").start_values, "VehicleSpeed": pytest.approx(33.3)})


def test_accepted_frame_updates_rx_state(host, vds, channel, network):
    _feed(host, vds, channel, [_vds_frame(network, 0, speed=55.55)])
    assert host.stats.accepted == 1
    assert host.rx_state["VDS_Status"]["VehicleSpeed"] == pytest.approx(55.55)


def test_acceptance_filter_hides_other_messages(host, vds, channel, network):
    other = network.message("BMS_Status")
    vds.send(can.Message(arbitration_id=other.frame_id, data=other.codec.encode({}, 0), is_extended_id=False))
    channel.deliver()
    assert host.bus.drain() == []


def test_receive_ignores_unknown_ids(host, network):
    other = network.message("BMS_Status")
    host.receive([can.Message(arbitration_id=other.frame_id, data=other.codec.encode({}, 0))])
    assert host.stats.accepted == 0 and host.stats.rejected == 0


def test_corrupted_frame_is_rejected(host, vds, channel, network):
    _feed(host, vds, channel, [_vds_frame(network, 0, speed=10.0)])
    before = dict(host.rx_state["VDS_Status"])
    bad = _vds_frame(network, 1, speed=99.0, corrupt=True)
    assert network.message("VDS_Status").codec.decode(bytes(bad.data), {}) == CRC_MISMATCH
    _feed(host, vds, channel, [bad])
    assert host.stats.crc_errors == 1
    assert host.stats.accepted == 1
    assert host.stats.rejected == 1
    assert host.rx_state["VDS_Status"] == before


def test_wrong_length_is_rejected(host, network):
    good = _vds_frame(network, 0, speed=20.0)
    short = can.Message(arbitration_id=good.arbitration_id, data=good.data[:7], is_extended_id=False)
    host.receive([short])
    assert host.stats.length_errors == 1 and host.stats.accepted == 0
    assert host.rx_state["VDS_Status"]["VehicleSpeed"] == 0.0


def test_repeated_counter_is_stale(host, vds, channel, network):
    _feed(host, vds, channel, [_vds_frame(network, 5, speed=10.0)])
    _feed(host, vds, channel, [_vds_frame(network, 5, speed=20.0)])
    assert host.stats.stale_counter == 1
    assert host.stats.accepted == 1
    assert host.rx_state["VDS_Status"]["VehicleSpeed"] == pytest.approx(10.0)
    _feed(host, vds, channel, [_vds_frame(network, 6, speed=30.0)])
    assert host.stats.accepted == 2 and host.stats.counter_gaps == 0
    assert host.rx_state["VDS_Status"]["VehicleSpeed"] == pytest.approx(30.0)


def test_counter_jump_counts_gaps(host, vds, channel, network):
    _feed(host, vds, channel, [_vds_frame(network, 0), _vds_frame(network, 3)])
    assert host.stats.counter_gaps == 2
    _feed(host, vds, channel, [_vds_frame(network, 15), _vds_frame(network, 1)])  # 4..14 missing, then 0
    assert host.stats.counter_gaps == 2 + 11 + 1
    assert host.stats.accepted == 4 and host.stats.rejected == 0


def test_wraparound_is_not_a_gap(host, vds, channel, network):
    _feed(host, vds, channel, [_vds_frame(network, k % 16) for k in range(10, 40)])
    assert host.stats.accepted == 30
    assert host.stats.counter_gaps == 0 and host.stats.rejected == 0


def test_100_ms_message_is_sent_every_10th_tick(network, channel):
    class Slow(FakeDriver):
        tx = {"DRIVER_Pedals": ("AccelPedalPos",), "DRIVER_Status": ("TargetSpeed",)}

        def step(self, t_s, rx):
            return {}

    host = EcuHost(Slow(), network, channel.connect, TICK_NS)
    sent = []
    channel.add_tap(lambda m: sent.append((tick, m.arbitration_id)))
    try:
        for tick in range(25):
            host.step(tick, tick / 100)
            channel.deliver()
    finally:
        host.bus.shutdown()
    status_id = network.message("DRIVER_Status").frame_id
    pedals_id = network.message("DRIVER_Pedals").frame_id
    ticks = [k for k, arb_id in sent if arb_id == status_id]
    assert [k for k, arb_id in sent if arb_id == pedals_id] == list(range(25))
    assert ticks == [0, 10, 20]


# --- network.require --------------------------------------------------------------------------

def test_require_accepts_the_fake(network):
    network.require("DRIVER", FakeDriver.tx, FakeDriver.rx)


def test_require_rejects_unknown_node(network):
    from hil.errors import DbcError

    with pytest.raises(DbcError, match="node 'NOPE' is not in the DBC"):
        network.require("NOPE", {}, {})


def test_require_rejects_tx_the_node_does_not_send(network):
    from hil.errors import DbcError

    with pytest.raises(DbcError, match="not sent by DRIVER"):
        network.require("DRIVER", {"VDS_Status": ("VehicleSpeed",)}, {})


def test_require_rejects_unknown_message(network):
    from hil.errors import DbcError

    with pytest.raises(DbcError, match="does not define"):
        network.require("DRIVER", {}, {"NO_Such": ()})


def test_require_rejects_missing_signal(network):
    from hil.errors import DbcError

    with pytest.raises(DbcError, match="lacks signal"):
        network.require("DRIVER", {"DRIVER_Pedals": ("AccelPedalPos", "Bogus")}, {})
    with pytest.raises(DbcError, match="lacks signal"):
        network.require("DRIVER", {}, {"VDS_Status": ("VdsStatusCounter",)})  # E2E signals are not data


def test_host_refuses_an_ecu_the_dbc_does_not_allow(network, channel):
    from hil.errors import DbcError

    class Liar(FakeDriver):
        tx = {"HVSC_MotorCmd": ("MotorTorqueReq",)}

    with pytest.raises(DbcError):
        EcuHost(Liar(), network, channel.connect, TICK_NS)


class _MessageBus:
    """A bus without the lockstep ``send_frame``: the host must hand it ``can.Message`` objects."""

    def __init__(self):
        self.sent = []

    def send(self, msg):
        self.sent.append(msg)


def test_a_bus_without_send_frame_gets_messages(network):
    bus = _MessageBus()
    host = EcuHost(FakeDriver(), network, lambda node, rx_ids: bus, TICK_NS)
    host.step(0, 0.0)
    pedals = network.message("DRIVER_Pedals")
    assert [(type(m), m.arbitration_id, m.is_extended_id, m.dlc) for m in bus.sent] == [
        (can.Message, pedals.frame_id, False, 8)]
    assert bytes(bus.sent[0].data) == pedals.codec.encode(FakeDriver().step(0.0, {"VDS_Status": {}})["DRIVER_Pedals"], 0)


def test_receive_frames_takes_the_lockstep_tuples(host, vds, channel, network):
    for counter in (0, 1):
        vds.send(_vds_frame(network, counter, speed=20.0 + counter))
    channel.deliver()
    host.receive_frames(host.bus.drain_frames())
    assert host.stats.accepted == 2
    assert host.rx_state["VDS_Status"]["VehicleSpeed"] == pytest.approx(21.0)
