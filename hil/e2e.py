"""End-to-end protection of a frame: 4-bit alive counter and SAE J1850 CRC-8.

CRC-8/SAE-J1850: polynomial 0x1D, initial value 0xFF, final xor 0xFF, no
reflection; check value over b"123456789" is 0x4B.
"""

from __future__ import annotations

from collections.abc import Iterable

POLY = 0x1D
INIT = 0xFF
XOR_OUT = 0xFF
COUNTER_MODULO = 16


def _make_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ POLY) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


CRC8_TABLE = _make_table()


def crc8_j1850(data: Iterable[int]) -> int:
    """CRC-8/SAE-J1850 of the given bytes."""
    crc = INIT
    table = CRC8_TABLE
    for b in data:
        crc = table[crc ^ b]
    return crc ^ XOR_OUT


def next_counter(counter: int) -> int:
    """The alive counter that follows ``counter``."""
    return (counter + 1) % COUNTER_MODULO
