"""End-to-end protection of a frame: 4-bit alive counter and SAE J1850 CRC-8.

The counter arithmetic is here and nowhere else: :func:`next_counter` (the
sender's step), :func:`counter_gap` (the frames a receiver missed) and the
tables the per-frame paths index instead of calling them (``NEXT_COUNTER``,
``COUNTER_STEPS``), built from those two functions.

CRC-8/SAE-J1850: polynomial 0x1D, initial value 0xFF, final xor 0xFF, no
reflection; check value over b"123456789" is 0x4B.
"""

from __future__ import annotations

from collections.abc import Iterable

POLY = 0x1D
INIT = 0xFF
XOR_OUT = 0xFF
COUNTER_MODULO = 16
#: the bits of a counter field: ``raw & COUNTER_MASK`` is the counter a field carries
COUNTER_MASK = COUNTER_MODULO - 1
#: :data:`COUNTER_STEPS` row of a receiver that has no counter yet, and column of a message without one
NO_COUNTER = COUNTER_MODULO
#: :data:`COUNTER_STEPS` entry for a counter equal to the last one
REPEATED = -1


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


def counter_gap(last: int, counter: int) -> int:
    """How many counters lie strictly between ``last`` and ``counter`` (0: ``counter`` follows ``last``;
    15: the two are equal, a repeat as far as the arithmetic goes)."""
    return (counter - last - 1) % COUNTER_MODULO


#: ``NEXT_COUNTER[c] == next_counter(c)``, for a sender's per-frame path
NEXT_COUNTER = tuple(next_counter(c) for c in range(COUNTER_MODULO))

#: ``COUNTER_STEPS[last][counter]``: what a receiver that last accepted ``last`` makes of ``counter``:
#: the frames missing before it (``counter_gap``), or ``REPEATED``. Row ``NO_COUNTER`` (nothing accepted
#: yet) and column ``NO_COUNTER`` (a message without a counter) are all 0: nothing to check.
COUNTER_STEPS = tuple(
    tuple(0 if NO_COUNTER in (last, c) else REPEATED if c == last else counter_gap(last, c)
          for c in range(COUNTER_MODULO + 1))
    for last in range(COUNTER_MODULO + 1))
