"""Frame codecs compiled once from a DBC message.

A :class:`Codec` turns physical signal values into a payload with its alive
counter and CRC set, and back, with the E2E checks done on the way in. For the
common layout (little-endian integer signals, no multiplexing) the encoder and
decoder are generated as straight-line Python when the network is built, so
the per-frame path is a handful of integer operations; any other layout falls
back to cantools' own codec with the same contract.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from hil.e2e import COUNTER_MASK, CRC8_TABLE, INIT, NO_COUNTER, XOR_OUT, crc8_j1850

#: ``decode`` return values besides a counter 0..15 (and ``NO_COUNTER``, from :mod:`hil.e2e`).
CRC_MISMATCH = -1
BAD_LENGTH = -2

Encode = Callable[[Mapping[str, float], int], bytes]
Decode = Callable[[bytes, dict], int]


@dataclass(frozen=True)
class E2ELayout:
    """Where a message keeps its alive counter and CRC (either may be absent)."""

    counter_signal: str | None
    crc_signal: str | None
    crc_byte: int | None


def e2e_layout(message) -> E2ELayout:
    """Find the ``...Counter`` (4 bit) and ``...CRC`` (8 bit, byte-aligned) signals."""
    counter = next((s for s in message.signals if s.name.endswith("Counter") and s.length == 4), None)
    crc = next((s for s in message.signals if s.name.endswith("CRC") and s.length == 8), None)
    crc_byte = None
    if crc is not None:
        aligned = crc.start % 8 == (0 if crc.byte_order == "little_endian" else 7)
        if not aligned:
            raise ValueError(f"{message.name}.{crc.name}: CRC signal must fill one byte")
        crc_byte = crc.start // 8
    return E2ELayout(counter and counter.name, crc and crc.name, crc_byte)


def _fast_path_ok(message) -> bool:
    return (not message.is_multiplexed() and not message.is_container and all(
        s.byte_order == "little_endian" and not s.is_float for s in message.signals))


def _crc_lines(length: int, crc_byte: int, src: str) -> list[str]:
    idx = [i for i in range(length) if i != crc_byte]
    lines = [f"c = T[{INIT} ^ {src}[{idx[0]}]]"] + [f"c = T[c ^ {src}[{i}]]" for i in idx[1:]]
    return lines + [f"c ^= {XOR_OUT}"]


def field_limits(length: int, is_signed: bool) -> tuple[int, int]:
    """The lowest and highest raw value a ``length``-bit field holds."""
    if is_signed:
        return -(1 << (length - 1)), (1 << (length - 1)) - 1
    return 0, (1 << length) - 1


def _raw_limits(sig) -> tuple[int, int]:
    """The raw values an encoder saturates to: the field, narrowed to the DBC's minimum and maximum."""
    lo, hi = field_limits(sig.length, sig.is_signed)
    scale, offset = sig.scale, sig.offset
    if sig.minimum is not None and sig.maximum is not None and scale:
        a, b = sorted(((sig.minimum - offset) / scale, (sig.maximum - offset) / scale))
        lo, hi = max(lo, round(a)), min(hi, round(b))
    return lo, hi


def _compile_fast(message, layout: E2ELayout) -> tuple[Encode, Decode]:
    length = message.length
    data_signals = [s for s in message.signals if s.name not in (layout.counter_signal, layout.crc_signal)]
    enc = ["def encode(v, counter):", "    r = 0"]
    dec = ["def decode(b, out):", f"    if len(b) != {length}: return {BAD_LENGTH}"]
    if layout.crc_byte is not None:
        dec += ["    " + line for line in _crc_lines(length, layout.crc_byte, "b")]
        dec.append(f"    if c != b[{layout.crc_byte}]: return {CRC_MISMATCH}")
    dec.append("    r = int.from_bytes(b, 'little')")
    for s in data_signals:
        lo, hi = _raw_limits(s)
        start = s.raw_initial if s.raw_initial is not None else 0
        default = start * s.scale + s.offset
        mask = (1 << s.length) - 1
        enc += [f"    x = round((v.get({s.name!r}, {default!r}) - {s.offset!r}) / {s.scale!r})",
                f"    x = {lo} if x < {lo} else ({hi} if x > {hi} else x)",
                f"    r |= (x & {mask}) << {s.start}"]
        dec.append(f"    x = (r >> {s.start}) & {mask}")
        if s.is_signed:
            dec.append(f"    if x & {1 << (s.length - 1)}: x -= {1 << s.length}")
        dec.append(f"    out[{s.name!r}] = x * {s.scale!r} + {s.offset!r}")
    if layout.counter_signal is not None:
        c = message.get_signal_by_name(layout.counter_signal)
        enc.append(f"    r |= (counter & {COUNTER_MASK}) << {c.start}")
        dec.append(f"    return (r >> {c.start}) & {COUNTER_MASK}")
    else:
        dec.append(f"    return {NO_COUNTER}")
    if layout.crc_byte is not None:
        enc.append(f"    b = r.to_bytes({length}, 'little')")
        enc += ["    " + line for line in _crc_lines(length, layout.crc_byte, "b")]
        enc.append(f"    return (r | (c << {8 * layout.crc_byte})).to_bytes({length}, 'little')")
    else:
        enc.append(f"    return r.to_bytes({length}, 'little')")
    namespace = {"T": CRC8_TABLE}
    exec(compile("\n".join(enc + dec), f"<codec {message.name}>", "exec"), namespace)  # noqa: S102
    return namespace["encode"], namespace["decode"]


def _compile_fallback(message, layout: E2ELayout) -> tuple[Encode, Decode]:
    e2e = {n for n in (layout.counter_signal, layout.crc_signal) if n}
    defaults = {s.name: (s.raw_initial or 0) * s.scale + s.offset for s in message.signals}
    bounds = {s.name: sorted((lo * s.scale + s.offset, hi * s.scale + s.offset))
              for s in message.signals if not s.is_float for lo, hi in [_raw_limits(s)]}
    crc_byte = layout.crc_byte

    def encode(values: Mapping[str, float], counter: int) -> bytes:
        full = {**defaults, **values}
        for name, (lo, hi) in bounds.items():
            full[name] = min(max(full[name], lo), hi)
        if layout.counter_signal:
            full[layout.counter_signal] = counter & COUNTER_MASK
        data = bytearray(message.encode(full, scaling=True, strict=False))
        if crc_byte is not None:
            data[crc_byte] = crc8_j1850(data[:crc_byte] + data[crc_byte + 1:])
        return bytes(data)

    def decode(data: bytes, out: dict) -> int:
        if len(data) != message.length:
            return BAD_LENGTH
        if crc_byte is not None and crc8_j1850(data[:crc_byte] + data[crc_byte + 1:]) != data[crc_byte]:
            return CRC_MISMATCH
        decoded = message.decode(data, decode_choices=False, scaling=True)
        out.update({k: v for k, v in decoded.items() if k not in e2e})
        return int(decoded[layout.counter_signal]) if layout.counter_signal else NO_COUNTER

    return encode, decode


@dataclass(frozen=True)
class Codec:
    """Compiled encode/decode of one message.

    ``encode(values, counter) -> bytes`` takes physical values (missing ones
    take the DBC start value; out-of-range ones saturate) and sets counter and
    CRC. ``decode(data, out) -> int`` checks length and CRC, writes physical
    values into ``out`` and returns the alive counter, or ``NO_COUNTER``,
    ``CRC_MISMATCH`` or ``BAD_LENGTH``.
    """

    encode: Encode
    decode: Decode
    layout: E2ELayout
    compiled: bool


def compile_codec(message) -> Codec:
    """Compile the codec of a cantools ``Message``."""
    layout = e2e_layout(message)
    fast = _fast_path_ok(message)
    encode, decode = (_compile_fast if fast else _compile_fallback)(message, layout)
    return Codec(encode, decode, layout, fast)
