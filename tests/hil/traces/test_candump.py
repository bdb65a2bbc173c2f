"""The candump writer's frame-fields path (``on_frame``): what a lockstep run logs without making a
``can.Message`` per frame is byte for byte what the message path writes."""

from __future__ import annotations

import can

from hil.cycles import load_cycle, truncate
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.runner import run_lockstep
from hil.traces import open_writer
from hil.traces.logset import open_logs
from hil.vehicles import load_vehicle
from tests.hil.traces.conftest import HEADER, write


def test_frame_fields_write_what_messages_write_restamping_included(tmp_path, short_frames):
    # every other frame 4 µs late, so time steps back where two frames share a tick
    frames = [can.Message(timestamp=m.timestamp + (4e-6 if k % 2 == 0 else 0.0), arbitration_id=m.arbitration_id,
                          is_extended_id=m.is_extended_id, data=m.data, check=False) for k, m in enumerate(short_frames)]
    by_message = write(tmp_path / "m.log", frames)
    with open_writer(tmp_path / "f.log", HEADER) as w:
        for m in frames:
            w.on_frame(m.timestamp, m.arbitration_id, m.is_extended_id, m.data)
        restamped = w.restamped
    assert restamped > 0
    assert (tmp_path / "f.log").read_bytes() == by_message.read_bytes()


def test_a_log_set_takes_frame_fields_only_where_every_writer_does(tmp_path):
    with open_logs([tmp_path / "a.log", tmp_path / "b.log"], HEADER) as both:
        assert both.on_frame is not None
    with open_logs([tmp_path / "a.log", tmp_path / "a.asc"], HEADER) as mixed:
        assert mixed.on_frame is None  # the ASC writer takes messages: then every writer gets those


def test_a_lockstep_runs_candump_log_is_its_frames_as_messages_would_write_them(tmp_path):
    cycle, seen = truncate(load_cycle("udds"), 3.0), []
    result = run_lockstep(load_vehicle("conv-100kw"), cycle, Network.from_file(DBC_DEFAULT), [tmp_path / "run.log"],
                          listeners=[seen.append])
    assert len(seen) == result.timing["frames"] > 1000
    write(tmp_path / "ref.log", seen)  # the message path (candump has no header)
    assert (tmp_path / "run.log").read_bytes() == (tmp_path / "ref.log").read_bytes()
