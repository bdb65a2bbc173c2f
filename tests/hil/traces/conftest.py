"""Short traces for the trace tests: frames of a few seconds of conv-100kw in lockstep."""

from __future__ import annotations

from pathlib import Path

import can
import pytest

from hil.runtime.bench_control import BenchEcu
from hil.cycles import load_cycle, truncate
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.lockstep import LockstepRun
from hil.traces import TraceHeader, open_writer
from hil.vehicles import load_vehicle

HEADER = TraceHeader("conv-100kw", "udds", str(DBC_DEFAULT))


def record(seconds: float) -> list[can.Message]:
    vehicle, network = load_vehicle("conv-100kw"), Network.from_file(DBC_DEFAULT)
    cycle = truncate(load_cycle("udds"), seconds)
    frames: list[can.Message] = []
    with LockstepRun(network, [*vehicle.build_ecus(cycle), BenchEcu("udds")]) as run:
        run.add_listener(frames.append)
        run.run(cycle.duration_s)
    return frames


@pytest.fixture(scope="session")
def short_frames() -> list[can.Message]:
    """3 s of conv-100kw on the UDDS: every frame, in bus order, virtual time."""
    return record(3.0)


def write(path: Path, frames, header: TraceHeader = HEADER) -> Path:
    with open_writer(path, header) as w:
        for m in frames:
            w(m)
    return path


def write_as_stamped(path: Path, frames, header: TraceHeader = HEADER) -> Path:
    """Each frame with its own timestamp, bypassing the writers' monotone stamping (a foreign
    recorder's file, or a corrupt one)."""
    with open_writer(path, header) as w:
        for m in frames:
            w.write(m)
            w.frames += 1
    return path
