"""The first 120 s of a UDDS run of conv-100kw written in every format and checked against outside readers.

One run (module fixture, ~90,000 frames, 44 blocks of the block writers; 400 s, ~300,000 frames,
until 2026-12-22; the whole UDDS, 1,026,762 frames, was checked the same way
when the writers were built) writes all six logs. python-can reads each
back to the same frames; can-utils converts the candump and ASC files;
asammdf opens the MF4; cantools reads the candump log and the TRC file.
"""

from __future__ import annotations

import shutil
import subprocess
import sys

import can
import pytest

from hil.cycles import load_cycle, truncate
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.runner import run_lockstep
from hil.traces import WRITERS, open_reader
from hil.traces.candump import parse_line
from hil.vehicles import load_vehicle

SUFFIXES = sorted(WRITERS)
SEGMENT_S = 120.0


@pytest.fixture(scope="module")
def udds_logs(tmp_path_factory):
    pytest.importorskip("asammdf", reason="asammdf is needed to write and read MF4 (pip install asammdf)")
    d = tmp_path_factory.mktemp("udds")
    paths = {s: d / f"conv-100kw-udds{s}" for s in SUFFIXES}
    cycle = truncate(load_cycle("udds"), SEGMENT_S)
    result = run_lockstep(load_vehicle("conv-100kw"), cycle, Network.from_file(DBC_DEFAULT), list(paths.values()))
    with open(paths[".log"]) as f:
        reference = [parse_line(line.strip()) for line in f]
    return result, paths, reference


def _same(a: can.Message, b: can.Message) -> bool:
    return a.arbitration_id == b.arbitration_id and bytes(a.data) == bytes(b.data)


@pytest.mark.slow
def test_the_candump_log_has_every_frame_of_the_run(udds_logs):
    result, _, reference = udds_logs
    assert len(reference) == result.timing["frames"] > 80_000


@pytest.mark.slow
@pytest.mark.parametrize("suffix", SUFFIXES)
def test_python_can_reads_back_every_frame(udds_logs, suffix):
    _, paths, reference = udds_logs
    back = list(can.LogReader(paths[suffix]))
    assert len(back) == len(reference)
    assert all(_same(a, b) for a, b in zip(reference, back))
    assert max(abs(a.timestamp - b.timestamp) for a, b in zip(reference, back)) < 1e-6  # virtual time, to the µs
    assert back[0].timestamp == 0.0 and back[-1].timestamp == pytest.approx(SEGMENT_S)


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".asc", ".blf", ".trc", ".mf4"])
def test_the_header_records_vehicle_cycle_and_dbc(udds_logs, suffix):
    reader = open_reader(udds_logs[1][suffix])
    next(iter(reader))
    assert (reader.header.vehicle, reader.header.cycle) == ("conv-100kw", "udds")
    assert reader.header.dbc == str(DBC_DEFAULT) and reader.header.time_base == "virtual"


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        pytest.skip(f"{name} not installed (can-utils: apt-get install can-utils; .ci/run installs it)")
    return path


@pytest.mark.slow
def test_can_utils_log2asc_converts_the_candump_log(udds_logs, tmp_path):
    _, paths, reference = udds_logs
    out = tmp_path / "log2asc.asc"
    subprocess.run([_tool("log2asc"), "-I", str(paths[".log"]), "-O", str(out), "can0"], check=True)
    back = list(can.ASCReader(out))
    assert len(back) == len(reference) and all(_same(a, b) for a, b in zip(reference, back))


@pytest.mark.slow
def test_can_utils_asc2log_converts_the_asc_file(udds_logs, tmp_path):
    _, paths, reference = udds_logs
    out = tmp_path / "asc2log.log"
    subprocess.run([_tool("asc2log"), "-I", str(paths[".asc"]), "-O", str(out)], check=True,
                   stderr=subprocess.DEVNULL)  # it says it cannot parse dates without the de_DE/en_US locales
    with open(out) as f:
        back = [parse_line(line.strip()) for line in f]
    assert len(back) == len(reference) and all(_same(a, b) for a, b in zip(reference, back))
    t0 = back[0].timestamp  # asc2log adds the header date (or now, without locales): compare offsets
    assert max(abs(b.timestamp - t0 - a.timestamp) for a, b in zip(reference[::997], back[::997])) < 1e-5


@pytest.mark.slow
def test_asammdf_opens_the_mf4_and_finds_the_frames(udds_logs):
    from asammdf import MDF
    _, paths, reference = udds_logs
    with MDF(paths[".mf4"]) as mdf:
        ids = mdf.get("CAN_DataFrame.ID", 0)
        assert len(ids.samples) == len(reference)
        assert list(ids.samples[:1000]) == [m.arbitration_id for m in reference[:1000]]
        assert ids.timestamps[0] == 0.0 and ids.timestamps[-1] == pytest.approx(SEGMENT_S)
        assert mdf.header.start_time.timestamp() == 0.0
        assert "conv-100kw" in mdf.header.comment


@pytest.mark.slow
def test_cantools_decode_reads_the_candump_log(udds_logs, tmp_path):
    _, paths, reference = udds_logs
    head = tmp_path / "head.log"
    with open(paths[".log"]) as src, open(head, "w") as dst:
        dst.writelines(line for _, line in zip(range(20_000), src))
    with open(head) as f:
        out = subprocess.run([sys.executable, "-m", "cantools", "decode", "--single-line", str(DBC_DEFAULT)],
                             stdin=f, capture_output=True, text=True, check=True).stdout
    lines = out.splitlines()
    assert len(lines) == 20_000 and all(" :: " in ln and "Unknown frame id" not in ln for ln in lines)
    # the HVSC sends first (0 ms into the tick), the DRIVER 8 ms later
    assert lines[0].startswith("(0.000000) can0 0A1#") and "HVSC_EngineCmd(" in lines[0]
    assert any(ln.startswith("(0.008000) can0 080#") and "DRIVER_Pedals(" in ln for ln in lines)


@pytest.mark.slow
def test_cantools_logreader_reads_candump_and_trc_in_full(udds_logs):
    from cantools.logreader import Parser
    _, paths, reference = udds_logs
    for suffix in (".log", ".trc"):
        with open(paths[suffix]) as f:
            frames = [fr for fr in Parser(f) if fr is not None]
        assert len(frames) == len(reference), suffix
        assert [fr.frame_id for fr in frames[-5:]] == [m.arbitration_id for m in reference[-5:]]
