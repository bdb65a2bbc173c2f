"""Vector binary logging (``.blf``), on python-can's ``BLFWriter`` with its defects fixed.

python-can 4.6 (1) truncates each frame's time offset to whole nanoseconds
(``int``), so 0.29 s reads back as 0.289999999 s; (2) writes the file header
(object count, file size) only in ``stop()``, and a container only every
128 KiB, so a run that dies leaves a file whose header says it is empty and
whose last seconds are missing. Here offsets are rounded, every block is one
container written at once, and after each the header is rewritten to count
exactly what is on disk. The run header is an ``APP_TEXT`` object
(measurement comment), which python-can's reader skips.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import can
from can.io.blf import (LOG_CONTAINER, LOG_CONTAINER_STRUCT, OBJ_HEADER_BASE_STRUCT, OBJ_HEADER_V1_STRUCT,
                        TIME_ONE_NANS, ZLIB_DEFLATE)

from hil.traces.base import BlockWriter, TraceHeader

APP_TEXT = 65
#: source (0: measurement comment), reserved, text length, reserved
APP_TEXT_STRUCT = struct.Struct("<LLLL")


class _BLFWriter(can.BLFWriter):
    def __init__(self, path: Path, header: TraceHeader) -> None:
        super().__init__(path)
        self._on_disk = 0  # objects in containers already written
        self._text = "\n".join(["powertrain-hil trace", *header.lines()]).encode("ascii", "replace")

    def _add_object(self, obj_type: int, data: bytes, timestamp: float | None = None) -> None:
        if timestamp is None:
            timestamp = self.stop_timestamp or 0.0
        if self.start_timestamp is None:
            self.start_timestamp = int(timestamp * 1000) / 1000  # the header keeps milliseconds
            text = self._text
            self._add_object(APP_TEXT, APP_TEXT_STRUCT.pack(0, 0, len(text), 0) + text, timestamp)
        self.stop_timestamp = timestamp
        offset_ns = max(round((timestamp - self.start_timestamp) * 1e9), 0)
        header_size = OBJ_HEADER_BASE_STRUCT.size + OBJ_HEADER_V1_STRUCT.size
        obj_size = header_size + len(data)
        self._buffer += [OBJ_HEADER_BASE_STRUCT.pack(b"LOBJ", header_size, 1, obj_size, obj_type),
                         OBJ_HEADER_V1_STRUCT.pack(TIME_ONE_NANS, 0, 0, offset_ns), data,
                         b"\x00" * (obj_size % 4)]  # BLF pads by size % 4 (readers expect it)
        self._buffer_size += obj_size + obj_size % 4
        self.object_count += 1
        if self._buffer_size >= self.max_container_size:
            self._flush()

    def _flush(self) -> None:
        """All buffered objects as one container, then a header that counts them."""
        if self.file.closed or not self._buffer:
            return
        raw = b"".join(self._buffer)
        self._buffer, self._buffer_size = [], 0
        packed = zlib.compress(raw, self.compression_level)
        obj_size = OBJ_HEADER_BASE_STRUCT.size + LOG_CONTAINER_STRUCT.size + len(packed)
        self.file.write(b"".join([OBJ_HEADER_BASE_STRUCT.pack(b"LOBJ", OBJ_HEADER_BASE_STRUCT.size, 1, obj_size,
                                                              LOG_CONTAINER),
                                  LOG_CONTAINER_STRUCT.pack(ZLIB_DEFLATE, len(raw)), packed,
                                  b"\x00" * (obj_size % 4)]))
        self.uncompressed_size += OBJ_HEADER_BASE_STRUCT.size + LOG_CONTAINER_STRUCT.size + len(raw)
        self._on_disk = self.object_count
        end = self.file.tell()
        self.file.seek(0)
        self._write_header(end)
        self.file.seek(end)
        self.file.flush()


class BlfWriter(BlockWriter):
    suffix = ".blf"

    def __init__(self, path: str | Path, header: TraceHeader | None = None) -> None:
        super().__init__(path, header)
        self._inner = _BLFWriter(self.path, self.header)
        self.write = self._inner.on_message_received

    def flush_block(self) -> None:
        self._inner._flush()

    def close(self) -> None:
        self._inner.stop()


def read_app_text(path: Path) -> str | None:
    """The measurement comment of a BLF file we wrote (in its first container), if any."""
    with open(path, "rb") as f:
        f.seek(144)
        head = f.read(OBJ_HEADER_BASE_STRUCT.size)
        if len(head) < OBJ_HEADER_BASE_STRUCT.size:
            return None
        sig, _, _, size, kind = OBJ_HEADER_BASE_STRUCT.unpack(head)
        if sig != b"LOBJ" or kind != LOG_CONTAINER:
            return None
        body = f.read(size - OBJ_HEADER_BASE_STRUCT.size)
    try:
        data = zlib.decompressobj().decompress(body[LOG_CONTAINER_STRUCT.size:])
    except zlib.error:
        return None
    if len(data) < 32 + APP_TEXT_STRUCT.size or data[:4] != b"LOBJ":
        return None
    _, _, _, size, kind = OBJ_HEADER_BASE_STRUCT.unpack_from(data)
    if kind != APP_TEXT:
        return None
    _, _, length, _ = APP_TEXT_STRUCT.unpack_from(data, 32)
    return data[32 + APP_TEXT_STRUCT.size:32 + APP_TEXT_STRUCT.size + length].decode("ascii", "replace")
