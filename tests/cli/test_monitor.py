"""``hil monitor`` in a pseudo-terminal: a trace played into the screen, ``q`` and Ctrl-C quit with the
terminal restored; a live udp_multicast bus; without a terminal, the last screen of a trace printed."""

from __future__ import annotations

import fcntl
import os
import re
import select
import shlex
import signal
import struct
import subprocess
import sys
import termios
import time

import pytest

from hil.network import Network
from hil.paths import DBC_DEFAULT
from tests.hil.traces.conftest import record, write
from tests.realtime_runs import in_netns, netns_available

ROWS, COLS = 50, 120
RIGHT = re.compile(rb"\x1b\[([0-9]*)C")
MOVE = re.compile(rb"\x1b\[[0-9]+;[0-9]+H|\r\n?")
ANSI = re.compile(rb"\x1b(\[[0-9;?]*[ -/]*[@-~]|[()][0-9A-B]|[=>78M])")
#: a group of our own, so that other benches' traffic on the default one stays out of the test
GROUP = "239.74.163.219"


@pytest.fixture(scope="module")
def trace(tmp_path_factory):
    return write(tmp_path_factory.mktemp("monitor") / "t.blf", record(2.0))


def _terminal_child() -> None:
    """In the child: the pty as controlling terminal, and SIGINT at its default, as a shell gives it
    (an xdist worker ignores SIGINT, and a child that inherits that never gets KeyboardInterrupt)."""
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


class Screen:
    """``hil monitor ...`` on the slave side of a pty of ROWS x COLS, TERM=xterm."""

    def __init__(self, *args: str, command: list[str] | None = None) -> None:
        self.master, slave = os.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", ROWS, COLS, 0, 0))
        env = {**os.environ, "TERM": "xterm", "LINES": str(ROWS), "COLUMNS": str(COLS)}
        command = command or [sys.executable, "-m", "hil", "monitor", *args]
        self.proc = subprocess.Popen(command, stdin=slave, stdout=slave,
                                     stderr=slave, env=env, start_new_session=True,
                                     preexec_fn=_terminal_child)
        os.close(slave)
        self.raw = b""

    def read(self, timeout_s: float) -> None:
        end = time.monotonic() + timeout_s
        while (left := end - time.monotonic()) > 0 and select.select([self.master], [], [], left)[0]:
            try:
                chunk = os.read(self.master, 65536)
            except OSError:   # the child closed the terminal
                return
            if not chunk:
                return
            self.raw += chunk

    @property
    def text(self) -> str:
        """What was written, cursor moves right as spaces, to a new row as a new line, other escapes dropped."""
        raw = RIGHT.sub(lambda m: b" " * int(m[1] or 1), self.raw)
        return ANSI.sub(b"", MOVE.sub(b"\n", raw)).decode(errors="replace")

    def repainted(self, *needles: str, timeout_s: float = 10.0) -> None:
        """Wait for ``needles`` on a whole repainted screen (Ctrl-L): curses draws only what changed."""
        end = time.monotonic() + timeout_s
        while True:
            self.read(0.3)
            self.raw = b""
            self.send(b"\x0c")
            self.read(0.5)
            if all(n in self.text for n in needles) or time.monotonic() > end:
                break
        missing = [n for n in needles if n not in self.text]
        assert not missing, (missing, self.text[-3000:])

    def wait_for(self, *needles: str, timeout_s: float = 10.0) -> None:
        end = time.monotonic() + timeout_s
        while not all(n in self.text for n in needles) and time.monotonic() < end:
            self.read(0.1)
        missing = [n for n in needles if n not in self.text]
        assert not missing, (missing, self.text[-3000:])

    def send(self, data: bytes) -> None:
        os.write(self.master, data)

    def exit_code(self, timeout_s: float = 5.0) -> int:
        end = time.monotonic() + timeout_s
        while self.proc.poll() is None and time.monotonic() < end:
            self.read(0.1)
        self.read(0.2)
        return self.proc.wait(0.1)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        os.close(self.master)


@pytest.fixture
def screen():
    opened: list[Screen] = []

    def start(*args, command=None) -> Screen:
        opened.append(Screen(*map(str, args), command=command))
        return opened[-1]
    yield start
    for s in opened:
        s.close()


def test_a_trace_on_screen_q_quits(screen, trace):
    s = screen("--trace", trace, "--speed", "2")
    s.wait_for("DRIVER_Pedals")
    s.repainted("end of trace; q quits", "HVSC_Status", "DRIVER_Pedals", "ECM_Status", "HvscState: Ready",
                "GearActual: Gear1", "HVSC Ready   DiagCode 0x0000 none", "2.0 s  |  ")   # 2 s at speed 2: 1 s
    started = time.monotonic()
    s.send(b"q")
    assert s.exit_code() == 0 and time.monotonic() - started < 3.0
    assert s.raw.rstrip().endswith(b"\x1b[?1049l") or b"\x1b[?1049l" in s.raw[-200:]   # screen restored
    assert "Traceback" not in s.text


def test_ctrl_c_exits_cleanly_with_the_terminal_restored(screen, trace):
    s = screen("--trace", trace, "--speed", "0.2")          # still playing when interrupted
    s.wait_for("DRIVER_Pedals")
    s.send(b"\x03")
    assert s.exit_code(timeout_s=15.0) == 0   # a clean exit, not a fast one: the q test times that
    assert b"\x1b[?1049l" in s.raw[-200:] and "Traceback" not in s.text and "interrupted" not in s.text


def test_sigterm_too_restores_the_terminal(screen, trace):
    s = screen("--trace", trace, "--speed", "0.2")
    s.wait_for("DRIVER_Pedals")
    s.proc.send_signal(signal.SIGTERM)
    assert s.exit_code(timeout_s=15.0) == 0 and b"\x1b[?1049l" in s.raw[-200:]


SENDER = f"""
import time, can
from hil.network import Network
from hil.paths import DBC_DEFAULT
network = Network.from_file(DBC_DEFAULT)
pedals, status = network.message("DRIVER_Pedals"), network.message("HVSC_Status")
time.sleep(2.0)   # the monitor is listening by then
with can.Bus(interface="udp_multicast", channel="{GROUP}") as bus:
    for i in range(300):   # 3 s: pedals every 10 ms, status every 100 ms
        bus.send(can.Message(arbitration_id=pedals.frame_id, is_extended_id=False,
                             data=pedals.codec.encode({{"AccelPedalPos": 12.5, "PedalValid": 1}}, i % 16)))
        if i % 10 == 0:
            bus.send(can.Message(arbitration_id=status.frame_id, is_extended_id=False,
                                 data=status.codec.encode({{"HvscState": 2, "DiagCode": 0x5001}}, i // 10 % 16)))
        time.sleep(0.01)
"""


@pytest.mark.realtime
@pytest.mark.skipif(not netns_available(), reason="needs `unshare -n` (a private network namespace)")
def test_a_live_bus(screen):
    """Sender and monitor in a network namespace of their own: nothing leaves this machine."""
    py = shlex.quote(sys.executable)
    script = (f"({py} -c {shlex.quote(SENDER)} &) && "
              f"exec {py} -m hil monitor --bus udp_multicast --channel {GROUP}")
    s = screen(command=in_netns("sh", "-c", script))
    s.wait_for(f"hil monitor udp_multicast:{GROUP}", "(no HVSC_Status yet)")   # listening
    s.repainted("DRIVER_Pedals", "AccelPedalPos: 12.5 %", "PedalValid: Valid",
                "HVSC Degraded   DiagCode 0x5001 lost_frames BENCH_Control (input named from the DBC")
    s.send(b"q")
    assert s.exit_code() == 0


def _monitor(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hil", "monitor", *map(str, args)], capture_output=True,
                          text=True, timeout=30)


def test_without_a_terminal_a_trace_s_last_screen_is_printed(trace):
    r = _monitor("--trace", trace)
    assert r.returncode == 0, r.stderr
    assert "HvscState: Ready" in r.stdout and "ECM_Status" in r.stdout
    assert r.stdout.splitlines()[1] == "HVSC Ready   DiagCode 0x0000 none"


def test_the_diag_code_named_after_the_trace_header_s_vehicle(tmp_path):
    network = Network.from_file(DBC_DEFAULT)
    status = network.message("HVSC_Status")
    frames = record(1.0)
    last = max(i for i, m in enumerate(frames) if m.arbitration_id == status.frame_id)
    counter = status.codec.decode(bytes(frames[last].data), {})
    frames[last].data = bytearray(status.codec.encode({"HvscState": 3, "DiagCode": 0x1003}, counter))
    path = write(tmp_path / "t.asc", frames)
    header = _monitor("--trace", path).stdout.splitlines()[1]
    assert header == "HVSC SafeState   DiagCode 0x1003 timeout ECM_Status"          # conv-100kw's HVSC
    assert _monitor("--trace", path, "--vehicle", "bev").stdout.splitlines()[1] == \
        "HVSC SafeState   DiagCode 0x1003 timeout DRIVER_Pedals"                       # another HVSC's third input


def test_a_bus_needs_a_terminal(hil):
    r = hil("monitor", "--bus", "virtual")
    assert r.code == 2 and "needs a terminal" in r.err
    assert hil("monitor", "--trace", "x.blf", "--speed", "0").code == 2


def test_a_multiplexed_dbc_on_screen_has_a_row_per_multiplexer_value(screen, tmp_path):
    """cantools' multiplex.dbc: values 8 and 24 each their row; the unlisted 5 is counted, not fatal."""
    from tests.hil.test_monitor import MULTIPLEX, _mux_frames
    log = write(tmp_path / "mux.log", _mux_frames())
    s = screen("--trace", log, "--dbc", MULTIPLEX, "--speed", "max")
    s.repainted("end of trace; q quits", "Message1 [Multiplexor=8]", "Message1 [Multiplexor=24]", "undecoded 20")
    s.send(b"p")
    s.repainted("paused: p goes on")
    s.send(b"pr")
    s.repainted("0 frames")
    s.send(b"q")
    assert s.exit_code() == 0 and "Traceback" not in s.text


def test_bad_bus_config(hil):
    r = hil("monitor", "--bus-config", "not a keyword", "--trace", "x.log")
    assert r.code == 2 and "--bus-config 'not a keyword': expected KEY=VALUE" in r.err


def test_bitrate_fd_and_bus_config_reach_python_can(monkeypatch):
    from types import SimpleNamespace

    import can

    from hil.cli.monitor import bus_options
    from hil.buses.connect import python_can_connect
    args = SimpleNamespace(bus_config=["data_bitrate=2000000", "app_name=CANoe", "receive_own_messages=true"],
                           bitrate=250_000, fd=True)
    options = bus_options(args)
    assert options == {"data_bitrate": 2_000_000, "app_name": "CANoe", "receive_own_messages": True,
                       "bitrate": 250_000, "fd": True}
    seen = {}
    monkeypatch.setattr(can, "Bus", lambda **kw: seen.update(kw) or "bus")
    assert python_can_connect("pcan", "PCAN_USBBUS1", options=options)("MONITOR", None) == "bus"
    assert seen == {"interface": "pcan", "channel": "PCAN_USBBUS1", "can_filters": None, **options}
