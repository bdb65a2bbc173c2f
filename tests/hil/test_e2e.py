"""hil.e2e: CRC-8/SAE-J1850 and the 4-bit alive counter."""

from __future__ import annotations

import random

from hil import e2e


def _crc8_bitwise(data: bytes) -> int:
    """Reference CRC-8/SAE-J1850, bit by bit: poly 0x1D, init 0xFF, xorout 0xFF, no reflection."""
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def test_check_value():
    assert e2e.crc8_j1850(b"123456789") == 0x4B


def test_empty_input_is_init_xor_xorout():
    assert e2e.crc8_j1850(b"") == 0x00 == e2e.INIT ^ e2e.XOR_OUT


def test_known_vectors():
    # AUTOSAR SWS CRC library, CRC-8 SAE-J1850 examples
    assert e2e.crc8_j1850(bytes(4)) == 0x59
    assert e2e.crc8_j1850(bytes([0xF2, 0x01, 0x83])) == 0x37
    assert e2e.crc8_j1850(bytes([0x0F, 0xAA, 0x00, 0x55])) == 0x79
    assert e2e.crc8_j1850(bytes([0xFF] * 4)) == 0x74


def test_table_matches_bitwise_reference():
    rng = random.Random(1850)
    for n in range(0, 12):
        for _ in range(50):
            data = bytes(rng.randrange(256) for _ in range(n))
            assert e2e.crc8_j1850(data) == _crc8_bitwise(data)


def test_accepts_any_iterable_of_ints():
    data = b"\x01\x02\x03\x04\x05\x06\x07"
    assert e2e.crc8_j1850(list(data)) == e2e.crc8_j1850(bytearray(data)) == e2e.crc8_j1850(data)


def test_detects_every_single_bit_error():
    rng = random.Random(7)
    data = bytes(rng.randrange(256) for _ in range(7))
    good = e2e.crc8_j1850(data)
    for bit in range(56):
        flipped = bytearray(data)
        flipped[bit // 8] ^= 1 << (bit % 8)
        assert e2e.crc8_j1850(flipped) != good, bit


def test_next_counter_wraps():
    assert e2e.next_counter(15) == 0
    assert [e2e.next_counter(c) for c in range(15)] == list(range(1, 16))
    seq = [0]
    for _ in range(40):
        seq.append(e2e.next_counter(seq[-1]))
    assert seq == [k % 16 for k in range(41)]


def test_counter_gap_counts_the_counters_in_between():
    assert e2e.counter_gap(3, 4) == 0
    assert e2e.counter_gap(0, 3) == 2
    assert e2e.counter_gap(15, 1) == 1  # 0 missing, across the wrap
    assert e2e.counter_gap(7, 7) == 15
    assert all(e2e.counter_gap(c, e2e.next_counter(c)) == 0 for c in range(16))


def test_the_per_frame_tables_are_the_two_functions():
    assert e2e.NEXT_COUNTER == tuple(e2e.next_counter(c) for c in range(16))
    steps = e2e.COUNTER_STEPS
    for last in range(16):
        for c in range(16):
            assert steps[last][c] == (e2e.REPEATED if c == last else e2e.counter_gap(last, c))
    assert set(steps[e2e.NO_COUNTER]) == {0}  # nothing accepted yet: nothing to compare
    assert {row[e2e.NO_COUNTER] for row in steps} == {0}  # a message without a counter
    assert e2e.COUNTER_MASK == 15 and e2e.NO_COUNTER == 16
