"""hil.codec: the compiled frame codec agrees with cantools byte for byte and does the E2E checks."""

from __future__ import annotations

import math
import random

import cantools
import pytest

from hil.codec import BAD_LENGTH, CRC_MISMATCH, NO_COUNTER, compile_codec, e2e_layout
from hil.e2e import crc8_j1850

MESSAGES = ["BENCH_Control", "DRIVER_Pedals", "HVSC_MotorCmd", "HVSC_EngineCmd", "HVSC_GenCmd",
            "HVSC_BrakeCmd", "HVSC_DriveCmd", "ECM_Status", "ECM_Limits", "MCU_Status", "MCU_Limits",
            "GCU_Status", "GCU_Power", "TCM_Status", "VDS_Status", "ECM_Fuel", "GCU_Fuel", "BMS_Status",
            "BMS_Limits", "HVSC_Status", "VDS_Motion", "DRIVER_Status", "NODE_Leave"]


def _data_signals(message, layout):
    return [s for s in message.signals if s.name not in (layout.counter_signal, layout.crc_signal)]


def _random_values(message, layout, rng):
    """Random physical values inside [min, max]; some on the raw grid, some between steps."""
    values = {}
    for s in _data_signals(message, layout):
        if rng.random() < 0.5:
            values[s.name] = rng.uniform(s.minimum, s.maximum)
        else:
            lo, hi = sorted(((s.minimum - s.offset) / s.scale, (s.maximum - s.offset) / s.scale))
            values[s.name] = rng.randint(math.ceil(lo - 1e-6), math.floor(hi + 1e-6)) * s.scale + s.offset
    return values


def _cantools_bytes(message, layout, values, counter):
    """Reference payload: cantools packs, the CRC is computed here over the other bytes."""
    full = dict(values)
    full[layout.counter_signal] = counter
    full[layout.crc_signal] = 0
    data = message.encode(full, strict=False)
    crc_byte = layout.crc_byte
    full[layout.crc_signal] = crc8_j1850(data[:crc_byte] + data[crc_byte + 1:])
    return bytes(message.encode(full, strict=False))


@pytest.fixture(scope="module", params=MESSAGES)
def message(request, db):
    return db.get_message_by_name(request.param)


@pytest.fixture(scope="module")
def codec(message):
    return compile_codec(message)


def test_every_dbc_message_is_covered(db):
    assert sorted(MESSAGES) == sorted(m.name for m in db.messages)


def test_fast_path_is_used(codec, message):
    assert codec.compiled is True
    assert codec.layout.counter_signal.endswith("Counter")
    assert codec.layout.crc_signal.endswith("CRC")
    assert codec.layout.crc_byte == 7


def test_encode_matches_cantools(codec, message):
    rng = random.Random(f"encode-{message.name}")
    for i in range(40):
        values = _random_values(message, codec.layout, rng)
        counter = i % 16
        assert codec.encode(values, counter) == _cantools_bytes(message, codec.layout, values, counter), values


def test_decode_round_trips_within_half_a_step(codec, message):
    rng = random.Random(f"decode-{message.name}")
    for i in range(40):
        values = _random_values(message, codec.layout, rng)
        out = {}
        assert codec.decode(codec.encode(values, i % 16), out) == i % 16
        assert set(out) == set(values)
        for name, value in values.items():
            scale = message.get_signal_by_name(name).scale
            assert abs(out[name] - value) <= scale / 2 + 1e-9 * max(1.0, abs(value)), name


def test_decode_agrees_with_cantools(codec, message):
    rng = random.Random(f"cantools-decode-{message.name}")
    for i in range(20):
        data = codec.encode(_random_values(message, codec.layout, rng), i)
        out = {}
        codec.decode(data, out)
        ref = message.decode(data, decode_choices=False)
        assert ref[codec.layout.counter_signal] == i % 16
        for name, value in out.items():
            assert value == pytest.approx(ref[name], abs=1e-9), name


def test_counter_is_masked_to_four_bits(codec):
    out = {}
    assert codec.decode(codec.encode({}, 17), out) == 1


def test_every_single_bit_flip_is_a_crc_mismatch(codec, message):
    rng = random.Random(f"flip-{message.name}")
    data = codec.encode(_random_values(message, codec.layout, rng), 9)
    for bit in range(8 * len(data)):
        bad = bytearray(data)
        bad[bit // 8] ^= 1 << (bit % 8)
        out = {}
        assert codec.decode(bytes(bad), out) == CRC_MISMATCH, bit
        assert out == {}, bit


def test_wrong_length(codec):
    data = codec.encode({}, 0)
    for bad in (data[:7], data + b"\x00", b"", data[:1]):
        out = {}
        assert codec.decode(bad, out) == BAD_LENGTH
        assert out == {}


def test_decode_accepts_bytearray(codec):
    data = codec.encode({}, 4)
    assert codec.decode(bytearray(data), {}) == 4


def test_out_of_range_saturates(codec, message):
    signals = _data_signals(message, codec.layout)
    span = {s.name: s.maximum - s.minimum for s in signals}
    for side in ("max", "min"):
        values = {s.name: (s.maximum + 10 * span[s.name] if side == "max" else s.minimum - 10 * span[s.name])
                  for s in signals}
        out = {}
        assert codec.decode(codec.encode(values, 3), out) == 3
        for s in signals:
            limit = s.maximum if side == "max" else s.minimum
            tol = 1e-9 * max(1.0, abs(limit))
            assert abs(out[s.name] - limit) <= abs(s.scale) / 2 + tol, (s.name, side, out[s.name])
            assert s.minimum - tol <= out[s.name] <= s.maximum + tol, (s.name, side, out[s.name])


def test_missing_values_take_the_start_value(codec, message):
    out = {}
    codec.decode(codec.encode({}, 0), out)
    for s in _data_signals(message, codec.layout):
        start = (s.raw_initial or 0) * s.scale + s.offset
        assert out[s.name] == pytest.approx(start), s.name


def test_start_values_of_bms_status_and_pedals(db):
    bms = compile_codec(db.get_message_by_name("BMS_Status"))
    out = {}
    bms.decode(bms.encode({"PackCurrent": 12.3}, 0), out)
    assert out["SOC"] == pytest.approx(50.0)
    assert out["PackVoltage"] == pytest.approx(350.0)
    assert out["PackCurrent"] == pytest.approx(12.3)
    pedals = compile_codec(db.get_message_by_name("DRIVER_Pedals"))
    out = {}
    pedals.decode(pedals.encode({}, 0), out)
    assert out == {"AccelPedalPos": 0.0, "BrakePedalPos": 0.0, "PedalValid": 1.0}


def test_negative_values_of_signed_signals(db):
    codec = compile_codec(db.get_message_by_name("HVSC_MotorCmd"))
    out = {}
    codec.decode(codec.encode({"MotorTorqueReq": -123.4}, 0), out)
    assert out["MotorTorqueReq"] == pytest.approx(-123.4)


def test_signal_straddling_bytes(db):
    """TCM_Status.OutputTorque starts at bit 5: not byte-aligned, signed."""
    message = db.get_message_by_name("TCM_Status")
    codec = compile_codec(message)
    values = {"GearActual": 3, "ShiftInProgress": 1, "OutputTorque": -1, "InputSpeed": 16383.75}
    data = codec.encode(values, 2)
    assert data == _cantools_bytes(message, codec.layout, values, 2)
    out = {}
    assert codec.decode(data, out) == 2
    assert out == pytest.approx(values)


# --- fallback path (big-endian layout) ----------------------------------------------------------

@pytest.fixture(scope="module")
def fixture_db(fixtures_dir):
    return cantools.database.load_file(str(fixtures_dir / "big_endian_e2e.dbc"), strict=True)


@pytest.fixture(scope="module")
def be_message(fixture_db):
    return fixture_db.get_message_by_name("BE_Status")


@pytest.fixture(scope="module")
def be_codec(be_message):
    return compile_codec(be_message)


def test_big_endian_uses_the_fallback(be_codec):
    assert be_codec.compiled is False
    assert be_codec.layout.counter_signal == "BeStatusCounter"
    assert be_codec.layout.crc_signal == "BeStatusCRC"
    assert be_codec.layout.crc_byte == 7


def test_fallback_matches_cantools_and_round_trips(be_codec, be_message):
    rng = random.Random("fallback")
    for i in range(40):
        values = _random_values(be_message, be_codec.layout, rng)
        data = be_codec.encode(values, i % 16)
        assert data == _cantools_bytes(be_message, be_codec.layout, values, i % 16)
        out = {}
        assert be_codec.decode(data, out) == i % 16
        assert set(out) == set(values)
        for name, value in values.items():
            scale = be_message.get_signal_by_name(name).scale
            assert abs(out[name] - value) <= scale / 2 + 1e-9, name


def test_fallback_crc_and_length_checks(be_codec):
    data = be_codec.encode({"BeSpeed": 12.3, "BeTorque": -55.5, "BeMode": 2}, 5)
    for bit in range(64):
        bad = bytearray(data)
        bad[bit // 8] ^= 1 << (bit % 8)
        out = {}
        assert be_codec.decode(bytes(bad), out) == CRC_MISMATCH, bit
        assert out == {}
    assert be_codec.decode(data[:7], {}) == BAD_LENGTH
    assert be_codec.decode(data + b"\x00", {}) == BAD_LENGTH


def test_fallback_start_values(be_codec):
    out = {}
    assert be_codec.decode(be_codec.encode({}, 3), out) == 3
    assert out == pytest.approx({"BeSpeed": 25.0, "BeTorque": -10.0, "BeMode": 0})


def test_fallback_decodes_numbers_not_choice_names(be_codec):
    out = {}
    be_codec.decode(be_codec.encode({"BeMode": 2}, 0), out)
    assert out["BeMode"] == 2 and isinstance(out["BeMode"], (int, float))


def test_fallback_out_of_range_saturates(be_codec):
    out = {}
    be_codec.decode(be_codec.encode({"BeSpeed": 1e6, "BeTorque": -5000.0}, 1), out)
    assert out["BeSpeed"] == pytest.approx(6553.5)
    assert out["BeTorque"] == pytest.approx(-1000.0)


def test_message_without_e2e_returns_no_counter(fixture_db):
    codec = compile_codec(fixture_db.get_message_by_name("LE_Plain"))
    assert codec.compiled is True
    assert codec.layout.counter_signal is None and codec.layout.crc_signal is None
    data = codec.encode({"PlainA": 7, "PlainB": -3}, 5)
    assert len(data) == 4
    out = {}
    assert codec.decode(data, out) == NO_COUNTER
    assert out == {"PlainA": 7, "PlainB": -3}
    assert codec.decode(data[:3], {}) == BAD_LENGTH


def test_misaligned_crc_is_rejected(fixtures_dir):
    db = cantools.database.load_file(str(fixtures_dir / "misaligned_crc.dbc"), strict=True)
    with pytest.raises(ValueError, match="CRC signal must fill one byte"):
        e2e_layout(db.get_message_by_name("LE_BadCrc"))


ODD_CRC_DBC = '''VERSION ""
BU_: A B
BO_ 256 Odd: 5 A
 SG_ OddCRC : 0|8@1+ (1,0) [0|255] "" B
 SG_ Speed : 8|12@1+ (0.5,0) [0|2047] "" B
 SG_ OddCounter : 20|4@1+ (1,0) [0|15] "" B
 SG_ Level : 24|16@1- (0.25,-10) [-8000|8000] "" B
'''


def test_a_crc_in_the_first_byte_of_an_odd_length_frame():
    message = cantools.database.load_string(ODD_CRC_DBC, "dbc").get_message_by_name("Odd")
    codec = compile_codec(message)
    assert codec.compiled and codec.layout.crc_byte == 0
    rng = random.Random("odd")
    for counter in range(16):
        values = {"Speed": rng.uniform(0, 2047), "Level": rng.uniform(-8000, 8000)}
        data = codec.encode(values, counter)
        assert len(data) == 5 and data[0] == crc8_j1850(data[1:])
        out = {}
        assert codec.decode(data, out) == counter
        assert out["Speed"] == pytest.approx(values["Speed"], abs=0.25)
        assert out == {k: v for k, v in message.decode(data).items() if k in values}


# --- the codecs of a compiled build (tools/compile writes hil/dbc_codecs.py from codecs_module) -------------

@pytest.fixture(scope="module")
def codecs_as_module(db):
    """``codecs_module`` of the DBC, run as a module (pure Python: what mypyc compiles)."""
    import types

    from hil.codec import codecs_module
    module = types.ModuleType("dbc_codecs_under_test")
    exec(compile(codecs_module(db.messages), "dbc_codecs_under_test", "exec"), module.__dict__)  # noqa: S102
    return module


def test_the_written_codecs_are_the_generated_ones_renamed(codecs_as_module, message, codec):
    """Each message's pair in the module encodes and decodes as its exec'd codec does, value and type."""
    from hil.codec import codec_key, codec_source
    key = codec_key(codec_source(message, e2e_layout(message))[0])
    encode, decode = getattr(codecs_as_module, f"encode_{key}"), getattr(codecs_as_module, f"decode_{key}")
    rng = random.Random(message.frame_id)
    for counter in range(16):
        values = _random_values(message, codec.layout, rng)
        data = codec.encode(values, counter)
        assert encode(values, counter) == data
        ours, theirs = {}, {}
        assert decode(bytearray(data), theirs) == codec.decode(data, ours) == counter
        assert [(k, v, type(v)) for k, v in theirs.items()] == [(k, v, type(v)) for k, v in ours.items()]
    broken = bytes([data[0] ^ 1]) + data[1:]
    assert decode(broken, {}) == codec.decode(broken, {}) == CRC_MISMATCH


def test_a_build_with_the_codec_uses_it_and_any_other_source_is_execd(monkeypatch, codecs_as_module, db):
    import hil.codec as codec_module
    monkeypatch.setattr(codec_module, "_compiled_codecs", lambda: codecs_as_module)
    built = compile_codec(db.get_message_by_name("VDS_Status"))
    assert built.encode.__globals__ is built.decode.__globals__ is codecs_as_module.__dict__
    monkeypatch.setattr(codec_module, "codec_key", lambda source: "not-in-the-build")
    execd = compile_codec(db.get_message_by_name("VDS_Status"))
    assert execd.encode.__code__.co_filename == "<codec VDS_Status>"
