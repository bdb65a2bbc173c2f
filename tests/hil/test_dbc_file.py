"""The project DBC (dbc/powertrain.dbc): loadable by every tool, and laid out as the bench expects."""

from __future__ import annotations

import logging
import subprocess
import sys
from collections import Counter

import cantools
import pytest

canmatrix_formats = pytest.importorskip("canmatrix.formats")

NODES = {"DRIVER", "HVSC", "ECM", "MCU", "GCU", "BMS", "TCM", "VDS", "BENCH"}
#: the messages sent once on an event, not cyclically
EVENT = {"NODE_Leave"}
TEN_MS = {"DRIVER_Pedals", "HVSC_MotorCmd", "HVSC_EngineCmd", "HVSC_GenCmd", "HVSC_BrakeCmd",
          "HVSC_DriveCmd", "ECM_Status", "ECM_Limits", "MCU_Status", "MCU_Limits", "GCU_Status", "GCU_Power",
          "TCM_Status", "VDS_Status"}
HUNDRED_MS = {"BMS_Limits", "BMS_Status", "HVSC_Status", "DRIVER_Status", "BENCH_Control"}


def _send_type(message) -> str:
    attr = message.dbc.attributes["GenMsgSendType"]
    return attr.definition.choices[attr.value]


def _counter(message):
    return [s for s in message.signals if s.name.endswith("Counter")]


def _crc(message):
    return [s for s in message.signals if s.name.endswith("CRC")]


# --- loadable -----------------------------------------------------------------------------------

def test_loads_in_cantools_strict(dbc_path):
    db = cantools.database.load_file(str(dbc_path), database_format="dbc", strict=True)
    assert len(db.messages) == 23


def test_loads_in_canmatrix_without_warnings(dbc_path, caplog, db):
    with caplog.at_level(logging.DEBUG):
        matrix = canmatrix_formats.loadp_flat(str(dbc_path))
    bad = [r for r in caplog.records if r.levelno >= logging.WARNING]
    assert bad == [], [r.getMessage() for r in bad]
    assert {f.name for f in matrix.frames} == {m.name for m in db.messages}


def test_canmatrix_and_cantools_agree_on_layout(dbc_path, db):
    matrix = canmatrix_formats.loadp_flat(str(dbc_path))
    for frame in matrix.frames:
        message = db.get_message_by_name(frame.name)
        assert frame.arbitration_id.id == message.frame_id
        assert frame.size == message.length
        assert frame.cycle_time == (message.cycle_time or 0)  # canmatrix: 0 for an event message
        assert frame.attributes.get("GenMsgSendType") == ("NoMsgSendType" if frame.name in EVENT else "Cyclic")
        assert {s.name for s in frame.signals} == {s.name for s in message.signals}
        for sig in frame.signals:
            ref = message.get_signal_by_name(sig.name)
            assert (sig.start_bit, sig.size, sig.is_little_endian, sig.is_signed) == (
                ref.start, ref.length, ref.byte_order == "little_endian", ref.is_signed), sig.name
            assert float(sig.factor) == ref.scale and float(sig.offset) == ref.offset, sig.name


def test_cantools_dump_is_clean(dbc_path, db):
    proc = subprocess.run([sys.executable, "-m", "cantools", "dump", str(dbc_path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    for message in db.messages:
        assert message.name in proc.stdout


def test_hil_load_dbc_accepts_it(dbc_path):
    from hil.dbc import load_dbc

    assert {m.name for m in load_dbc(dbc_path).messages} >= TEN_MS | HUNDRED_MS


# --- content ------------------------------------------------------------------------------------

def test_nodes(db):
    assert {n.name for n in db.nodes} == NODES


def test_senders_and_receivers_are_nodes(db):
    for message in db.messages:
        # NODE_Leave: any ECU run outside the bench sends it (BO_TX_BU_), the one message with more senders
        senders = NODES - {"BENCH"} if message.name == "NODE_Leave" else {message.senders[0]}
        assert set(message.senders) == senders and senders <= NODES, message.name
        for sig in message.signals:
            assert sig.receivers and set(sig.receivers) <= NODES, (message.name, sig.name)


def test_every_message_is_cyclic_10_or_100_ms(db):
    for message in db.messages:
        assert message.length == 8, message.name
        if message.name in EVENT:
            assert message.cycle_time is None and _send_type(message) != "Cyclic", message.name
            continue
        assert message.cycle_time in (10, 100), message.name
        assert _send_type(message) == "Cyclic", message.name


def test_every_message_has_counter_and_crc(db):
    for message in db.messages:
        counters, crcs = _counter(message), _crc(message)
        assert len(counters) == 1 and counters[0].length == 4, message.name
        assert len(crcs) == 1 and crcs[0].length == 8, message.name
        crc = crcs[0]
        assert crc.byte_order == "little_endian" and crc.start % 8 == 0, message.name
        # the DBC comment promises counter in byte 6 bits 0-3 and CRC in byte 7
        assert (counters[0].start, counters[0].byte_order) == (48, "little_endian"), message.name
        assert crc.start == 56, message.name
        assert not counters[0].is_signed and not crc.is_signed, message.name


def test_torque_path_and_pedals_are_10_ms(db):
    for name in TEN_MS:
        assert db.get_message_by_name(name).cycle_time == 10, name
    for name in HUNDRED_MS:
        assert db.get_message_by_name(name).cycle_time == 100, name
    assert db.get_message_by_name("BMS_Limits").cycle_time == 100


def test_fast_torque_commands_have_higher_priority_than_slow_status(db):
    commands = [m.frame_id for m in db.messages if m.name.startswith("HVSC_") and m.name.endswith("Cmd")]
    assert len(commands) == 5 and all(db.get_message_by_frame_id(i).cycle_time == 10 for i in commands)
    slow = [m.frame_id for m in db.messages if m.cycle_time == 100 and "BENCH" not in m.senders]
    assert max(commands) < min(slow)
    fast = [m.frame_id for m in db.messages if m.cycle_time == 10]
    assert max(fast) < min(slow)


def test_value_tables(db):
    mode = db.get_message_by_name("HVSC_DriveCmd").get_signal_by_name("HvscMode").choices
    assert mode is not None and set(range(1, 6)) <= set(mode)
    assert str(mode[1]) == "ElectricOnly" and str(mode[5]) == "Braking"
    engine = db.get_message_by_name("ECM_Status").get_signal_by_name("EngineState").choices
    assert engine is not None and {0, 3} <= set(engine) and str(engine[0]) == "Off"
    gear = db.get_message_by_name("TCM_Status").get_signal_by_name("GearActual").choices
    assert gear is not None and set(range(0, 7)) <= set(gear) and str(gear[0]) == "Neutral"


def test_choices_fit_their_signal(db):
    for message in db.messages:
        for sig in message.signals:
            for value in (sig.choices or {}):
                assert 0 <= value < (1 << sig.length), (sig.name, value)
                assert sig.minimum <= value * sig.scale + sig.offset <= sig.maximum, (sig.name, value)


def test_limits_are_representable(db):
    """[min|max] lies inside the raw range (within one scale step)."""
    for message in db.messages:
        for sig in message.signals:
            lo = -(1 << (sig.length - 1)) if sig.is_signed else 0
            hi = (1 << (sig.length - 1)) - 1 if sig.is_signed else (1 << sig.length) - 1
            phys = sorted((lo * sig.scale + sig.offset, hi * sig.scale + sig.offset))
            assert sig.minimum >= phys[0] - abs(sig.scale), sig.name
            assert sig.maximum <= phys[1] + abs(sig.scale), sig.name
            assert sig.minimum < sig.maximum, sig.name


def test_start_values(db):
    bms = db.get_message_by_name("BMS_Status")
    assert bms.get_signal_by_name("SOC").initial == pytest.approx(50.0)
    assert db.get_message_by_name("DRIVER_Pedals").get_signal_by_name("PedalValid").raw_initial == 1


def test_signal_names_unique(db):
    names = Counter(s.name for m in db.messages for s in m.signals)
    assert [n for n, k in names.items() if k > 1] == []


def test_frame_ids_and_names_unique(db):
    assert len({m.frame_id for m in db.messages}) == len(db.messages)
    assert len({m.name for m in db.messages}) == len(db.messages)
    assert all(not m.is_extended_frame for m in db.messages)
