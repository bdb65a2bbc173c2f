"""ASAM MDF 4 bus logging (``.mf4``), written with asammdf in blocks.

python-can 4.6's ``MF4Writer`` (1) stores times relative to the moment the
file was opened, so a lockstep trace (virtual time from 0) gets negative
times of about -1.7e9 s and loses sub-microsecond precision; (2) calls
asammdf's ``extend`` once per frame, about 64 µs a frame (a minute for a UDDS
run). Here the time origin is the first frame's whole second (the epoch for
virtual time) and frames are appended a block at a time, in the same layout
(``CAN_DataFrame`` bus-event group), so python-can's ``MF4Reader`` and
asammdf read it. The run header is the file's comment; the DBC is attached.
MDF needs finalising, so the file is written in ``stop()`` (runs call it in a
``finally``; SIGTERM stops a run cleanly).
"""

from __future__ import annotations

from datetime import datetime, timezone
from hashlib import md5
from pathlib import Path

import can

from hil.errors import HilError
from hil.mf4_import import load_mf4
from hil.traces.base import BlockWriter, TraceHeader


class Mf4Writer(BlockWriter):
    suffix = ".mf4"

    def __init__(self, path: str | Path, header: TraceHeader | None = None) -> None:
        super().__init__(path, header)
        load_mf4()
        try:
            import numpy as np
            from asammdf import MDF, Signal
            from asammdf.blocks.v4_blocks import SourceInformation
            from asammdf.blocks.v4_constants import BUS_TYPE_CAN, SOURCE_BUS
            from can.io.mf4 import STD_DTYPE
        except ImportError:
            raise HilError(f"{self.path}: MF4 logs need asammdf: pip install asammdf "
                           "(or powertrain-hil[all])") from None
        self._np, self._dtype = np, STD_DTYPE
        with open(self.path, "wb"):  # fail now, not at the end of the run, if it cannot be written
            pass
        self._mdf = MDF(version="4.10")
        self._mdf.header.comment = "\n".join(["powertrain-hil trace", *self.header.lines()])
        attachment = None
        if self.header.dbc and Path(self.header.dbc).is_file():
            data = Path(self.header.dbc).read_bytes()
            attachment = (data, Path(self.header.dbc).name, md5(data).digest())
        self._mdf.append(Signal(name="CAN_DataFrame", samples=np.array([], dtype=STD_DTYPE),
                                timestamps=np.array([], dtype="<f8"), attachment=attachment,
                                source=SourceInformation(source_type=SOURCE_BUS, bus_type=BUS_TYPE_CAN)))
        self._origin: int | None = None
        self._rows: list[tuple] = []

    def write(self, msg: can.Message) -> None:
        if self._origin is None:
            self._origin = int(msg.timestamp)
            self._mdf.header.start_time = datetime.fromtimestamp(self._origin, timezone.utc)
        data = bytes(msg.data)
        channel = msg.channel if isinstance(msg.channel, int) else 0
        self._rows.append((msg.timestamp - self._origin, channel, msg.arbitration_id, int(msg.is_extended_id),
                           msg.dlc, len(data), data, 0 if msg.is_rx else 1))

    def flush_block(self) -> None:
        if not self._rows:
            return
        np, rows = self._np, self._rows
        self._rows = []
        samples = np.zeros(len(rows), dtype=self._dtype)
        times = np.array([r[0] for r in rows], dtype="<f8")
        for name, i in (("BusChannel", 1), ("ID", 2), ("IDE", 3), ("DLC", 4), ("DataLength", 5), ("Dir", 7)):
            samples[f"CAN_DataFrame.{name}"] = [r[i] for r in rows]
        payload = samples["CAN_DataFrame.DataBytes"]
        if all(r[5] == 8 for r in rows):  # the usual case, in one copy
            payload[:, :8] = np.frombuffer(b"".join(r[6] for r in rows), dtype="u1").reshape(-1, 8)
        else:
            for k, r in enumerate(rows):
                payload[k, :r[5]] = np.frombuffer(r[6], dtype="u1")
        self._mdf.extend(0, [(times, None), (samples, None)])

    def close(self) -> None:
        self.flush_block()
        try:
            self._mdf.save(self.path, overwrite=True, compression=2)
        finally:
            self._mdf.close()
