"""hil.dbc + hil.network: every message compiled once, indexed by name and id; bad DBCs are DbcErrors."""

from __future__ import annotations

import pytest

from hil.buses.lockstep import LockstepChannel
from hil.runtime.clock import VirtualClock
from hil.codec import compile_codec
from hil.dbc import load_dbc
from hil.ecu import EcuHost
from hil.errors import DbcError
from hil.network import CompiledMessage, Network


def test_indexes_agree(network, db):
    assert len(network.by_name) == len(network.by_id) == len(db.messages) == 23
    for m in db.messages:
        compiled = network.by_name[m.name]
        assert isinstance(compiled, CompiledMessage)
        assert network.by_id[m.frame_id] is compiled
        assert network.message(m.name) is compiled
        assert compiled.frame_id == m.frame_id and compiled.length == m.length


def test_nodes(network):
    assert set(network.nodes) == {"DRIVER", "HVSC", "ECM", "MCU", "GCU", "BMS", "TCM", "VDS", "BENCH"}


def test_compiled_message_fields(network):
    m = network.message("HVSC_EngineCmd")
    assert m.cycle_time_ns == 10_000_000
    assert m.senders == ("HVSC",)
    assert m.receivers == frozenset({"ECM", "GCU"})
    assert m.signals == ("EngineTorqueReq", "EngineSpeedReq", "EngineOnReq")
    assert m.has_e2e and m.codec.compiled
    assert not m.is_extended_id
    assert network.message("BMS_Limits").cycle_time_ns == 100_000_000


def test_start_values_exclude_e2e_signals(network):
    bms = network.message("BMS_Status")
    assert bms.start_values == pytest.approx({"SOC": 50.0, "PackVoltage": 350.0, "PackCurrent": 0.0})
    assert network.message("DRIVER_Pedals").start_values["PedalValid"] == 1


def test_compiled_codec_matches_a_fresh_one(network, db):
    for m in db.messages:
        values = {s: 1.0 for s in network.by_name[m.name].signals}
        assert network.by_name[m.name].codec.encode(values, 7) == compile_codec(m).encode(values, 7)


def test_unknown_message_is_a_dbc_error(network):
    with pytest.raises(DbcError, match="no message 'Nope'"):
        network.message("Nope")


@pytest.mark.parametrize(("fixture", "match"), [
    ("duplicate_frame_id.dbc", "duplicate frame id: 0x100"),
    ("no_messages.dbc", "defines no messages"),
    ("garbage.dbc", "not a valid DBC file"),
    ("overlapping_signals.dbc", "not a valid DBC file.*overlapping"),
    ("missing.dbc", "DBC file not found"),
])
def test_bad_dbc_files(fixtures_dir, fixture, match):
    path = fixtures_dir / fixture
    with pytest.raises(DbcError, match=match) as info:
        load_dbc(path)
    assert str(path) in str(info.value)


def test_misaligned_crc_is_a_dbc_error(fixtures_dir):
    with pytest.raises(DbcError, match="LE_BadCrc.BadCRC: CRC signal must fill one byte"):
        Network.from_file(fixtures_dir / "misaligned_crc.dbc")


def test_fallback_codec_through_a_host(fixtures_dir):
    """A big-endian message (cantools fallback) works end to end through EcuHost."""
    net = Network.from_file(fixtures_dir / "big_endian_e2e.dbc")
    assert not net.message("BE_Status").codec.compiled

    class Sender:
        node, period_s = "SENDER", 0.01
        tx, rx = {"BE_Status": ("BeSpeed",)}, {}

        def step(self, t_s, rx):
            return {"BE_Status": {"BeSpeed": 100 * t_s, "BeTorque": -20.5}}

    class Receiver:
        node, period_s = "RECEIVER", 0.01
        tx, rx = {}, {"BE_Status": ("BeSpeed", "BeTorque")}

        def step(self, t_s, rx):
            return {}

    channel = LockstepChannel(VirtualClock())
    tx = EcuHost(Sender(), net, channel.connect, 10_000_000)
    rx = EcuHost(Receiver(), net, channel.connect, 10_000_000)
    try:
        assert rx.rx_state["BE_Status"]["BeSpeed"] == pytest.approx(25.0)  # GenSigStartValue 250 * 0.1
        for k in range(20):
            tx.step(k, k / 100)
            channel.deliver()
            rx.receive(rx.bus.drain())
        assert rx.stats.accepted == 20 and rx.stats.rejected == 0 and rx.stats.counter_gaps == 0
        assert rx.rx_state["BE_Status"]["BeSpeed"] == pytest.approx(19.0)
        assert rx.rx_state["BE_Status"]["BeTorque"] == pytest.approx(-20.5)
    finally:
        tx.bus.shutdown()
        rx.bus.shutdown()


def test_signal_info_agrees_with_cantools(network, db):
    for m in db.messages:
        info = network.message(m.name).signal_info
        assert list(info) == [s.name for s in m.signals]
        for s in m.signals:
            i = info[s.name]
            assert (i.start, i.length, i.is_signed, i.scale, i.offset) == (s.start, s.length, s.is_signed,
                                                                           s.scale, s.offset)
            assert i.choices == {int(k): str(v) for k, v in (s.choices or {}).items()}
    status = network.signal("HVSC_Status", "HvscState")
    assert "Ready" in status.choices.values()
    assert network.message("BENCH_Control").attributes["GenMsgCycleTime"] == 100


def test_reaction_attributes_are_read_through_the_network(network):
    torque = network.signal("ECM_Status", "EngineTorque")
    assert torque.attributes["HilReactionTo"] == "HVSC_EngineCmd.EngineTorqueReq"


def test_field_and_physical_range(network):
    pedal = network.signal("DRIVER_Pedals", "AccelPedalPos")
    lo_raw, hi_raw = pedal.field_raw
    assert (lo_raw, hi_raw) == ((-(1 << (pedal.length - 1)), (1 << (pedal.length - 1)) - 1) if pedal.is_signed
                                else (0, (1 << pedal.length) - 1))
    assert pedal.physical_range == (pedal.minimum, pedal.maximum)
    assert pedal.to_raw(pedal.offset + 3 * pedal.scale) == 3


def test_rewrite_sets_a_raw_signal_and_keeps_the_crc_valid(network):
    m = network.message("ECM_Status")
    data = m.codec.encode({"EngineTorque": 50.0}, 7)
    raw = network.signal("ECM_Status", "EngineTorque").to_raw(80.0)
    out = m.rewrite(data, {"EngineTorque": raw})
    values = {}
    assert m.codec.decode(out, values) == 7 and values["EngineTorque"] == pytest.approx(80.0)
    assert m.counter_of(out) == 7 and m.raw_values(out)["EngineTorque"] == raw
    assert m.physical_values(b"\x00") == {}  # too short for cantools: no values, no exception


def test_unknown_signal_is_a_dbc_error(network):
    with pytest.raises(DbcError, match="no signal 'Nope'"):
        network.signal("ECM_Status", "Nope")


def test_only_the_network_door_imports_cantools():
    import ast
    from pathlib import Path
    door = {"dbc.py"}
    hil = Path(__file__).resolve().parents[2] / "hil"
    importers = []
    for path in hil.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            if any(n.split(".")[0] == "cantools" for n in names) and path.name not in door:
                importers.append(str(path.relative_to(hil)))
    assert importers == []
