"""Property tests (hypothesis) of what a real bus carries, against our DBC, cantools' sample DBCs and
random DBCs cantools writes: frames standard or extended, classical or FD, data, remote or error, any
length and payload. The decoder, the receiver check and the monitor never raise and agree with
cantools where cantools decodes; our trace writers and readers give every frame back; cycle CSVs
and ``--set`` values either load or are one ``HilError``.

The seed is fixed (``derandomize``), so a run is reproducible; the examples are enough to find each
defect issue 32 named (checked against the tree before its fixes): the DecodeError of an unlisted
multiplexer value (random multiplexed DBCs), error frames decoded as the message at id 0
(choices.dbc's ``Foo`` is id 0), extended frames matched to standard messages of their number,
remote frames counted as length faults, FD frames blanking a classical message's row.
"""

from __future__ import annotations

import math
from pathlib import Path

import can
import cantools
import pytest
from cantools.database.can import Database, Message, Signal
from cantools.database.conversion import BaseConversion
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hil.cycles import load_cycle
from hil.dbc import load_dbc
from hil.errors import HilError
from hil.frame_check import ERROR_FRAME, FD_FRAME, REMOTE_FRAME, UNKNOWN_ID, FrameChecker
from hil.monitor import MonitorModel
from hil.network import Network
from hil.overrides import parse_overrides
from hil.paths import DBC_DEFAULT
from hil.traces import open_reader, open_writer
from hil.traces.decode import FrameDecoder

FILES = Path(__file__).resolve().parents[1] / "files" / "cantools"
NETWORKS = {"ours": Network.from_file(DBC_DEFAULT),
            **{p.stem: Network.from_file(p) for p in sorted(FILES.glob("*.dbc"))}}
FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
PROPERTY = settings(derandomize=True, max_examples=300, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@st.composite
def frames(draw, network: Network, t: float = 0.0) -> can.Message:
    """A frame as a bus may carry it, its id often one of ``network``'s (either extended flag)."""
    known = [(m.frame_id, m.is_extended_id) for m in network.messages]
    frame_id, extended = draw(st.one_of(
        st.sampled_from(known) if known else st.nothing(),
        st.sampled_from(known).map(lambda k: (k[0] & 0x7FF, not k[1])) if known else st.nothing(),
        st.tuples(st.integers(0, 0x7FF), st.just(False)), st.tuples(st.integers(0, 0x1FFFFFFF), st.just(True))))
    kind = draw(st.sampled_from(["data", "data", "data", "remote", "error"]))
    fd = kind == "data" and draw(st.booleans())
    message = network.lookup(frame_id, extended)
    usual = [message.length] if message is not None else []
    length = draw(st.sampled_from(usual + list(FD_LENGTHS if fd else range(9))))
    data = b"" if kind != "data" else draw(st.binary(min_size=length, max_size=length))
    return can.Message(timestamp=t, arbitration_id=frame_id, is_extended_id=extended, is_fd=fd,
                       is_remote_frame=kind == "remote", is_error_frame=kind == "error",
                       dlc=length if kind == "remote" else None, data=data, check=False)


@st.composite
def random_networks(draw, tmp_dir: Path) -> Network:
    """A DBC cantools writes: 1-3 messages of little-endian signals side by side, maybe multiplexed."""
    messages, used = [], set()
    for k in range(draw(st.integers(1, 3))):
        extended = draw(st.booleans())
        frame_id = draw(st.integers(0, 0x1FFFFFFF if extended else 0x7FF).filter(lambda i: i not in used))
        used.add(frame_id)
        signals, start = [], 0
        mux = draw(st.booleans())
        if mux:
            signals.append(Signal("Mux", start=0, length=4, is_multiplexer=True))
            start = 4
        for n in range(draw(st.integers(1, 4))):
            length = draw(st.integers(1, 16))
            if start + length > 64:
                break
            scale = draw(st.sampled_from([1, 0.1, 0.5, 2]))
            signals.append(Signal(f"S{k}_{n}", start=start, length=length, is_signed=draw(st.booleans()),
                                  conversion=BaseConversion.factory(scale=scale, offset=draw(st.sampled_from([0, -40]))),
                                  multiplexer_ids=[n % 3] if mux else None, multiplexer_signal="Mux" if mux else None))
            start += length
        messages.append(Message(frame_id, f"M{k}", 8, signals, is_extended_frame=extended, senders=["N"]))
    path = tmp_dir / "random.dbc"  # one file: each example's network is read before the next is written
    path.write_text(Database(messages).as_dbc_string())
    return Network(path, load_dbc(path))


_ORACLES: dict[bytes, dict] = {}


def _oracle(network: Network) -> dict:
    """cantools' own reading of the network's DBC, by (frame id, extended): the reference decoder."""
    text = network.path.read_bytes()
    if text not in _ORACLES:
        db = cantools.database.load_string(text.decode("cp1252"), database_format="dbc", strict=False)
        _ORACLES[text] = {(m.frame_id, m.is_extended_frame): m for m in db.messages}
    return _ORACLES[text]


def _agrees_with_cantools(network: Network, msg: can.Message, decoded) -> None:
    m = _oracle(network)[msg.arbitration_id, msg.is_extended_id]
    try:
        reference = m.decode(bytes(msg.data), decode_choices=False, scaling=True)
    except Exception:
        reference = None
    if decoded.fault is None or decoded.fault.startswith(("gap", "stale")):
        assert reference is not None
        for name, value in decoded.values.items():
            assert math.isclose(value, reference[name], rel_tol=1e-9, abs_tol=1e-9), (name, value, reference)
    elif decoded.fault.startswith("undecoded"):
        assert reference is None  # cantools cannot decode it either


def _check_decoder(network: Network, burst: list[can.Message]) -> None:
    decoder, checker = FrameDecoder(network), FrameChecker(network)
    for msg in burst:
        kind, _ = checker.lookup(msg)
        d = decoder.decode(msg)
        if msg.is_error_frame:
            assert kind == ERROR_FRAME and d is not None and d.kind == ERROR_FRAME and d.values == {}
        elif network.lookup(msg.arbitration_id, msg.is_extended_id) is None:
            assert kind in (UNKNOWN_ID, REMOTE_FRAME) and (d is None or d.kind == REMOTE_FRAME)
        elif msg.is_remote_frame:
            assert d.kind == REMOTE_FRAME and d.fault is None
        elif msg.is_fd and not network.lookup(msg.arbitration_id, msg.is_extended_id).is_fd:
            assert d.kind == FD_FRAME and d.values == {} and d.fault is None
        else:
            assert d.kind is None
            _agrees_with_cantools(network, msg, d)
    n_data = sum(not (m.is_error_frame or m.is_remote_frame) for m in burst)
    assert sum(decoder.stats.faults.values()) <= n_data  # remote and error frames are no message's fault


@pytest.mark.parametrize("name", sorted(NETWORKS))
def test_decoding_any_frame_never_raises_and_agrees_with_cantools(name):
    network = NETWORKS[name]

    @PROPERTY
    @given(st.lists(frames(network), min_size=1, max_size=12))
    def check(burst):
        _check_decoder(network, burst)
        model = MonitorModel(network)
        for k, msg in enumerate(burst):
            msg.timestamp = 0.01 * k
            model.update(msg)
        assert model.render(100, 40)
        assert all(not (msg.is_remote_frame or msg.is_error_frame) for msg in burst) or \
            sum(model.decoder.stats.kinds.values()) >= sum(m.is_remote_frame or m.is_error_frame for m in burst)
    check()


def test_random_dbcs_cantools_writes(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dbc")

    @settings(derandomize=True, max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
    @given(st.data())
    def check(data):
        network = data.draw(random_networks(tmp))
        burst = data.draw(st.lists(frames(network), min_size=1, max_size=10))
        _check_decoder(network, burst)
    check()


#: what each format keeps of a frame: FD and error frames where it can say so; ``fd_empty``: a CAN FD
#: data frame of no bytes (python-can 4.6's ASC reader takes one back as a remote frame)
KEEPS = {".log": {"fd": True, "error": True, "fd_empty": True},
         ".asc": {"fd": True, "error": True, "fd_empty": False},
         ".blf": {"fd": True, "error": True, "fd_empty": True},
         ".trc": {"fd": True, "error": False, "fd_empty": True},
         ".csv": {"fd": False, "error": True, "fd_empty": False}}


@pytest.mark.parametrize("suffix", sorted(KEEPS))
def test_a_trace_gives_back_every_frame_it_was_given(suffix, tmp_path_factory):
    keeps = KEEPS[suffix]
    network = NETWORKS["ours"]
    tmp = tmp_path_factory.mktemp("round")

    @settings(derandomize=True, max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
    @given(st.lists(frames(network), min_size=1, max_size=20))
    def check(burst):
        kept = [m for m in burst if (keeps["fd"] or not m.is_fd) and (keeps["error"] or not m.is_error_frame)
                and (keeps["fd_empty"] or not (m.is_fd and not m.data and not m.is_remote_frame))]
        if not kept:
            return
        for k, m in enumerate(kept):
            m.timestamp = 1.0 + 0.001 * k
        path = tmp / f"t{suffix}"
        with open_writer(path) as w:
            for m in kept:
                w(m)
        back = list(open_reader(path))
        if suffix != ".blf":  # a text file whose last line has no newline reads the same
            path.write_bytes(path.read_bytes().rstrip(b"\r\n"))
            assert [(m.arbitration_id, bytes(m.data)) for m in open_reader(path)] == \
                [(m.arbitration_id, bytes(m.data)) for m in back]
        assert len(back) == len(kept), (len(back), len(kept))
        for a, b in zip(kept, back):
            assert (b.is_remote_frame, b.is_error_frame) == (a.is_remote_frame, a.is_error_frame), (a, b)
            if not a.is_error_frame:  # an error frame has no identifier on the bus
                assert (b.arbitration_id, b.is_extended_id) == (a.arbitration_id, a.is_extended_id), (a, b)
            if not a.is_error_frame and not a.is_remote_frame:
                assert bytes(b.data) == bytes(a.data) and b.is_fd == a.is_fd, (a, b)
            # times from the first frame: python-can reads an ASC file's times from its start
            assert abs((b.timestamp - back[0].timestamp) - (a.timestamp - kept[0].timestamp)) < 1e-4, (a, b)
    check()


@settings(derandomize=True, max_examples=300, deadline=None)
@given(st.text(st.characters(codec="utf-8", exclude_categories=["Cs"]), max_size=200) |
       st.lists(st.tuples(st.floats(allow_nan=True, allow_infinity=True), st.floats(allow_nan=True),
                          st.floats(-0.2, 0.2)), min_size=0, max_size=6).map(
           lambda rows: "time_s,speed_mps,grade\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in rows)))
def test_a_cycle_csv_loads_or_is_one_error(tmp_path_factory, text):
    path = tmp_path_factory.getbasetemp() / "prop_cycle.csv"
    path.write_text(text, encoding="utf-8")
    try:
        cycle = load_cycle(str(path))
    except HilError as exc:
        assert "\n" not in str(exc)
        return
    t = cycle.time_s
    assert len(t) >= 2 and t[0] >= 0 and all(b > a for a, b in zip(t, t[1:]))
    assert all(math.isfinite(v) and v >= 0 for v in cycle.speed_m_per_s)


@settings(derandomize=True, max_examples=300, deadline=None)
@given(st.lists(st.text(max_size=30) | st.builds(
    lambda k, v: f"{k}={v}", st.sampled_from(["glider.crr", "glider.mass_kg", "brakes.max_decel_g", "x.y"]),
    st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.text(max_size=8),
              st.integers().map(str))), max_size=3))
def test_a_set_value_parses_or_is_one_error(items):
    try:
        parsed = parse_overrides(items)
    except HilError as exc:
        assert "\n" not in str(exc)
        return
    assert isinstance(parsed, dict)
