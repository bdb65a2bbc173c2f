"""Frame codecs compiled once from a DBC message.

A :class:`Codec` turns physical signal values into a payload with its alive
counter and CRC set, and back, with the E2E checks done on the way in. For the
common layout (little-endian integer signals, no multiplexing) the encoder and
decoder are generated as straight-line Python when the network is built, so
the per-frame path is a handful of integer operations; any other layout falls
back to cantools' own codec with the same contract. A compiled build
(``tools/compile``) writes the shipped DBC's generated codecs out as
``hil.dbc_codecs`` and compiles them: a message whose generated source is the
same (:func:`codec_key`) takes its compiled twin.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache

from hil.e2e import COUNTER_MASK, NO_COUNTER, crc8_j1850

#: ``decode`` return values besides a counter 0..15 (and ``NO_COUNTER``, from :mod:`hil.e2e`).
CRC_MISMATCH = -1
BAD_LENGTH = -2
#: a payload cantools cannot decode (a multiplexer value the DBC does not list, say): fallback codecs only
UNDECODABLE = -3

Encode = Callable[[Mapping[str, float], int], bytes]
Decode = Callable[[bytes | bytearray, dict], int]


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


@lru_cache(maxsize=None)
def _crc_table(n: int, offset: int, width: int) -> tuple[int, ...]:
    """The CRC-8 of an ``n``-byte input is affine in its bits: ``crc(x) = crc(0) ^ XOR of
    table[chunk]`` over its chunks; this is the table of the ``width``-byte chunk (1 or 2) at byte
    ``offset``, indexed by the chunk's little-endian value."""
    zero = crc8_j1850(bytes(n))
    single = [[crc8_j1850(bytes(i) + bytes([v]) + bytes(n - i - 1)) ^ zero for v in range(256)]
              for i in range(offset, offset + width)]
    if width == 1:
        return tuple(single[0])
    lo, hi = single
    return tuple(lo[w & 255] ^ hi[w >> 8] for w in range(65536))


def _crc_expr(length: int, crc_byte: int, tables: dict[str, tuple[int, int, int]], suffix: str) -> str:
    """An expression of ``r`` (the payload as a little-endian int, its CRC byte ignored) whose value is
    the CRC-8 of every byte but ``crc_byte``: one table lookup per two bytes (:func:`_crc_table`, whose
    arguments go into ``tables`` under the name the expression uses)."""
    positions = [i for i in range(length) if i != crc_byte]
    n = len(positions)
    terms = [str(crc8_j1850(bytes(n)))]
    i = 0
    while i < n:
        width = 2 if i + 1 < n and positions[i + 1] == positions[i] + 1 else 1
        name = f"T{suffix}_{len(terms)}"
        tables[name] = (n, i, width)
        shift = f"(r >> {8 * positions[i]})" if positions[i] else "r"
        top = positions[i] + width == length  # nothing above the chunk in r
        terms.append(f"{name}[{shift}]" if top else f"{name}[{shift} & {(1 << 8 * width) - 1}]")
        i += width
    return " ^ ".join(terms)


def _scaled(raw: str, scale, offset) -> str:
    """``raw * scale + offset`` as written for the decoder, without the operations that change nothing
    (the same value and type: ``* 1`` of an int, ``+ 0`` unless it turns a ``-0.0`` into ``0.0``)."""
    exact = isinstance(scale, int) and isinstance(offset, int)
    expr = raw if isinstance(scale, int) and scale == 1 else f"{raw} * {scale!r}"
    if offset == 0 and (exact or (isinstance(scale, float) and scale > 0)):
        return expr
    return f"{expr} + {offset!r}"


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


def _encode_lines(s) -> list[str]:
    """Saturate one signal's raw value and put it into ``r``."""
    lo, hi = _raw_limits(s)
    start = s.raw_initial if s.raw_initial is not None else 0
    default = start * s.scale + s.offset
    mask = (1 << s.length) - 1
    value = f"v.get({s.name!r}, {default!r})" + (f" - {s.offset!r}" if s.offset != 0 else "")
    in_field = 0 <= lo and max(lo, hi) <= mask  # saturated, the raw value needs no mask
    field = "x" if in_field else f"(x & {mask})"
    return [f"    x = round(({value}) / {s.scale!r})",
            f"    x = {lo} if x < {lo} else ({hi} if x > {hi} else x)",
            f"    r |= {field} << {s.start}" if s.start else f"    r |= {field}"]


def _decode_value(s) -> str:
    """One signal's physical value out of ``r``."""
    raw = f"(r >> {s.start}) & {(1 << s.length) - 1}" if s.start else f"r & {(1 << s.length) - 1}"
    if s.is_signed:  # two's complement: flip the sign bit, subtract its weight
        sign = 1 << (s.length - 1)
        raw = f"(({raw} ^ {sign}) - {sign})"
    elif s.scale != 1 or not isinstance(s.scale, int):
        raw = f"({raw})"
    return _scaled(raw, s.scale, s.offset)


def codec_source(message, layout: E2ELayout, suffix: str = "") -> tuple[str, dict[str, tuple[int, int, int]]]:
    """The source of a fast-path message's ``encode{suffix}`` and ``decode{suffix}``, typed for mypyc, and
    the CRC tables it names (name → :func:`_crc_table` arguments)."""
    length, crc_byte = message.length, layout.crc_byte
    tables: dict[str, tuple[int, int, int]] = {}
    data_signals = [s for s in message.signals if s.name not in (layout.counter_signal, layout.crc_signal)]
    enc = [f"def encode{suffix}(v: Mapping[str, float], counter: int) -> bytes:", "    x: int", "    r = 0"]
    dec = [f"def decode{suffix}(b, out: dict[str, Any]) -> int:",  # b: bytes or bytearray (python-can)
           f"    if len(b) != {length}: return {BAD_LENGTH}",
           "    r = int.from_bytes(b, 'little')"]
    if crc_byte is not None:
        crc = _crc_expr(length, crc_byte, tables, suffix)
        dec.append(f"    if {crc} != (r >> {8 * crc_byte}) & 255: return {CRC_MISMATCH}")
    for s in data_signals:
        enc += _encode_lines(s)
        dec.append(f"    out[{s.name!r}] = {_decode_value(s)}")
    if layout.counter_signal is not None:
        c = message.get_signal_by_name(layout.counter_signal)
        enc.append(f"    r |= (counter & {COUNTER_MASK}) << {c.start}")
        dec.append(f"    return (r >> {c.start}) & {COUNTER_MASK}")
    else:
        dec.append(f"    return {NO_COUNTER}")
    if crc_byte is not None:
        enc += [f"    c = {_crc_expr(length, crc_byte, tables, suffix)}",
                f"    return (r | (c << {8 * crc_byte})).to_bytes({length}, 'little')"]
    else:
        enc.append(f"    return r.to_bytes({length}, 'little')")
    return "\n".join(enc + dec) + "\n", tables


def codec_key(source: str) -> str:
    """The name under which a compiled build (``tools/compile``) keeps the codec of this source."""
    return hashlib.sha256(source.encode()).hexdigest()[:16]


def _compiled_codecs():
    """``hil.dbc_codecs`` (the shipped DBC's codecs, written and compiled by ``tools/compile``), or None."""
    try:
        from hil import dbc_codecs
    except ImportError:
        return None
    return dbc_codecs


def _compile_fast(message, layout: E2ELayout) -> tuple[Encode, Decode]:
    """The message's generated codec: its compiled twin where a build has one (the same source, renamed:
    ``encode_KEY``), else this source ``exec``'d."""
    source, tables = codec_source(message, layout)
    built, key = _compiled_codecs(), codec_key(source)
    if built is not None and hasattr(built, f"decode_{key}"):
        return getattr(built, f"encode_{key}"), getattr(built, f"decode_{key}")
    namespace: dict = {name: _crc_table(*args) for name, args in tables.items()}
    exec(compile("from __future__ import annotations\n" + source, f"<codec {message.name}>", "exec"),  # noqa: S102
         namespace)
    return namespace["encode"], namespace["decode"]


def codecs_module(messages) -> str:
    """The source of ``hil.dbc_codecs``: the fast-path codecs of ``messages`` (cantools ``Message``), each
    as ``encode_KEY`` and ``decode_KEY`` (``codec_key`` of its source), for ``tools/compile``."""
    out = ['"""The shipped DBC\'s frame codecs, written by tools/compile from hil.codec (do not edit)."""', "",
           "from __future__ import annotations", "", "from collections.abc import Mapping",
           "from typing import Any, Final", "", "from hil.codec import _crc_table", ""]
    done = set()
    for message in messages:
        layout = e2e_layout(message)
        if not _fast_path_ok(message):
            continue
        key = codec_key(codec_source(message, layout)[0])
        if key in done:
            continue
        done.add(key)
        source, tables = codec_source(message, layout, f"_{key}")
        out += ["", f"# {message.name}", *(f"{name}: Final = _crc_table{args}" for name, args in tables.items()),
                "", source]
    return "\n".join(out)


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
        try:
            decoded = message.decode(data, decode_choices=False, scaling=True)
        except Exception:  # cantools raises DecodeError, and others for odd payloads: why is in undecodable_reason
            return UNDECODABLE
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


def undecodable_reason(message, data: bytes) -> str:
    """Why cantools cannot decode ``data`` as ``message`` (a decode that returned ``UNDECODABLE``)."""
    try:
        message.decode(data, decode_choices=False, scaling=True)
    except Exception as exc:
        text = str(exc).strip().splitlines()
        return text[0] if text else type(exc).__name__
    return "decodes now"


def compile_codec(message) -> Codec:
    """Compile the codec of a cantools ``Message``."""
    layout = e2e_layout(message)
    fast = _fast_path_ok(message)
    encode, decode = (_compile_fast if fast else _compile_fallback)(message, layout)
    return Codec(encode, decode, layout, fast)
