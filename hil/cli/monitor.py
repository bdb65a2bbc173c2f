"""``hil monitor``: a live terminal view of every message on the bus (curses).

Like ``cantools monitor``, plus the bench's checks: per message its decoded
signals (value-table names), period and jitter measured from the arrivals,
counter and CRC health; a header line with the HVSC state and ``DiagCode`` by
name. ``--bus``/``--channel`` as for ``hil run --realtime``; ``--trace FILE``
plays a recording into the view instead, at its recorded pace times
``--speed`` (``max``: as fast as it reads). ``q`` quits, so do Ctrl-C and SIGTERM (the terminal restored); the
arrows and PgUp/PgDn scroll, ``p`` pauses the screen (frames are still taken), ``r`` resets every count,
Ctrl-L repaints. ``--filter`` shows only some messages, ``--single-line`` one line a message;
``--bitrate``, ``--fd`` and ``--bus-config KEY=VALUE`` open a real interface (PCAN, Kvaser, slcan,
socketcan can0 ...) as python-can takes them, and the header's bus load is of ``--bitrate``. When standard output is not a terminal, a
``--trace`` is played at full speed and the last screen printed.

``DiagCode`` inputs are named after the HVSC of ``--vehicle`` (default: the
trace header's vehicle), else after the DBC (see :mod:`hil.diag`).
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Iterator
from itertools import chain

import can

from hil.cli.common import real_time_factor
from hil.buses.channels import DEFAULT_CHANNELS
from hil.runtime.clock import WallClock
from hil.cycles import load_cycle
from hil.diag import vehicle_inputs
from hil.errors import HilError
from hil.monitor import DEFAULT_BITRATE_BPS, MonitorModel
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.buses.connect import python_can_connect
from hil.traces import open_reader
from hil.vehicles import load_vehicle

#: screen refresh period (s)
REFRESH_S = 0.1
#: a screen this wide when printing without a terminal (characters)
PLAIN_WIDTH = 132


def add_subparser(sub) -> None:
    p = sub.add_parser("monitor", help="live view of the bus: values, period, jitter, counter/CRC health")
    p.add_argument("--bus", default="udp_multicast", metavar="INTERFACE",
                   help="python-can interface: udp_multicast, socketcan, virtual, ...")
    p.add_argument("--channel", default=None, metavar="CH",
                   help="bus channel (default: vcan0 for socketcan, 239.74.163.2 for udp_multicast)")
    p.add_argument("--trace", default=None, metavar="FILE", help="play a recorded trace instead of a bus")
    p.add_argument("--speed", default="1", metavar="N|max", help="--trace: real-time factor, or max")
    p.add_argument("--vehicle", default=None, metavar="NAME",
                   help="whose HVSC names the DiagCode inputs (default: the trace's header, else the DBC)")
    p.add_argument("--raw", action="store_true", help="numbers, not the DBC's value-table names")
    p.add_argument("--dbc", default=str(DBC_DEFAULT), metavar="FILE", help="network definition")
    p.add_argument("--filter", default=None, metavar="GLOBS",
                   help="only the messages whose names match: comma-separated globs, e.g. 'HVSC_*,ECM_Status'")
    p.add_argument("--single-line", action="store_true", help="each message's signals on its own row's line")
    p.add_argument("--bitrate", type=int, default=None, metavar="BPS",
                   help="the bus's bit rate: opens a real interface at it, and the load is of it (default "
                        f"{DEFAULT_BITRATE_BPS})")
    p.add_argument("--fd", action="store_true", help="open the interface for CAN FD (python-can's fd=True)")
    p.add_argument("--bus-config", action="append", default=[], metavar="KEY=VALUE",
                   help="another python-can keyword for the interface (e.g. data_bitrate=2000000, "
                        "app_name=CANoe, serial=123); numbers are read as numbers; repeatable")
    p.set_defaults(func=_do_monitor)


def bus_options(args) -> dict:
    """python-can's keyword arguments from ``--bitrate``, ``--fd`` and ``--bus-config KEY=VALUE``."""
    options: dict = {}
    for item in args.bus_config:
        key, sep, value = item.partition("=")
        if not sep or not key.isidentifier():
            raise HilError(f"--bus-config {item!r}: expected KEY=VALUE (a python-can keyword argument)")
        options[key] = _number_or_text(value)
    if args.bitrate is not None:
        if args.bitrate <= 0:
            raise HilError(f"--bitrate {args.bitrate}: expected a positive bit rate")
        options["bitrate"] = args.bitrate
    if args.fd:
        options["fd"] = True
    return options


def _number_or_text(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)



class TraceSource:
    """The frames of a trace, released at their recorded pace times ``speed`` (None: all at once)."""

    def __init__(self, frames: Iterator[can.Message], speed: float | None) -> None:
        self.frames, self.speed = frames, speed
        self.clock = WallClock()
        self.pending: can.Message | None = None
        self.t0_s: float | None = None
        self.done = False

    def poll(self, timeout_s: float) -> list[can.Message]:
        """The frames due within ``timeout_s`` (s), waiting for them; [] at the end of the trace."""
        deadline_ns = self.clock.now_ns() + int(timeout_s * 1e9)
        out: list[can.Message] = []
        while not self.done:
            msg = self.pending or next(self.frames, None)
            self.pending = None
            if msg is None:
                self.done = True
                break
            if self.t0_s is None:
                self.t0_s = msg.timestamp
            if self.speed is not None:
                due_ns = int((msg.timestamp - self.t0_s) / self.speed * 1e9)
                if due_ns > deadline_ns:
                    self.pending = msg
                    break
                if due_ns > self.clock.now_ns():
                    self.clock.sleep_until(due_ns)
            out.append(msg)
        if self.done or not out:
            self.clock.sleep_until(deadline_ns)
        return out

    def close(self) -> None:
        pass


class BusSource:
    """The frames arriving on a python-can bus."""

    def __init__(self, bus: can.BusABC) -> None:
        self.bus, self.done = bus, False
        self.clock = WallClock()

    def poll(self, timeout_s: float) -> list[can.Message]:
        """Every frame received within ``timeout_s`` (s)."""
        deadline_ns = self.clock.now_ns() + int(timeout_s * 1e9)
        out: list[can.Message] = []
        while (left_ns := deadline_ns - self.clock.now_ns()) > 0:
            msg = self.bus.recv(left_ns / 1e9)
            if msg is not None:
                out.append(msg)
        return out

    def close(self) -> None:
        self.bus.shutdown()


def _do_monitor(args) -> int:
    network = Network.from_file(args.dbc)
    speed = real_time_factor(args.speed)
    options = bus_options(args)
    vehicle_name = args.vehicle
    if args.trace:
        reader = open_reader(args.trace)
        frames = iter(reader)
        first = next(frames, None)      # the reader knows the trace's header once it has started
        frames = chain([first] if first is not None else [], frames)
        header = reader.header
        vehicle_name = vehicle_name or (header.vehicle if header else None)
        cycle_name = header.cycle if header and header.cycle else "udds"
    elif not sys.stdout.isatty():
        raise HilError("hil monitor needs a terminal (or --trace FILE, whose last screen is then printed)")
    inputs = None
    if vehicle_name:
        try:
            inputs = vehicle_inputs(load_vehicle(vehicle_name), load_cycle(cycle_name if args.trace else "udds"))
        except HilError:
            if args.vehicle:
                raise
            # a header naming a vehicle this install does not know: the DBC names the inputs
    if args.trace:
        source = TraceSource(frames, speed if sys.stdout.isatty() else None)
        label = args.trace
    else:
        channel = args.channel or DEFAULT_CHANNELS.get(args.bus, "hil")
        source = BusSource(python_can_connect(args.bus, channel, options=options)("MONITOR", None))
        label = f"{args.bus}:{channel}"
    model = MonitorModel(network, inputs, raw=args.raw, source=label, only=args.filter,
                         single_line=args.single_line, bitrate_bps=args.bitrate or DEFAULT_BITRATE_BPS)
    try:
        if not sys.stdout.isatty():
            while not source.done:
                for msg in source.poll(REFRESH_S):
                    model.update(msg)
            print("\n".join(model.render(PLAIN_WIDTH, 10_000)))
            return 0
        import curses

        def stop(signum, frame):
            raise KeyboardInterrupt
        previous = signal.signal(signal.SIGTERM, stop)   # SIGTERM too leaves the terminal as it was
        try:
            curses.wrapper(_screen, model, source)
        except KeyboardInterrupt:   # curses.wrapper has restored the terminal
            pass
        finally:
            signal.signal(signal.SIGTERM, previous)
    finally:
        source.close()
    return 0


def _screen(scr, model: MonitorModel, source) -> None:
    """The curses loop: take frames, redraw every ``REFRESH_S``, handle keys, until ``q``."""
    import curses
    try:
        curses.curs_set(0)
    except curses.error:
        pass
    scr.nodelay(True)
    scroll, paused, lines = 0, False, []
    while True:
        for msg in source.poll(REFRESH_S):
            model.update(msg)
        if source.done and not model.note:
            model.note = "end of trace; q quits"
        height, width = scr.getmaxyx()
        if not paused or not lines:
            lines = model.render(width - 1, height, scroll)
        scroll = model.scroll
        scr.erase()
        for y, line in enumerate(lines):
            attr = curses.A_BOLD if y < 3 else (curses.A_STANDOUT if y in model.alerts else curses.A_NORMAL)
            try:
                scr.addstr(y, 0, line, attr)
            except curses.error:   # the bottom-right cell
                pass
        scr.refresh()
        while (key := scr.getch()) != -1:
            if key in (ord("q"), ord("Q")):
                return
            if key == 12:   # Ctrl-L: repaint the whole screen
                scr.clear()
            if key in (ord("p"), ord("P"), ord(" ")):  # pause: the screen holds, frames are still taken
                paused = not paused
                model.note = "paused: p goes on" if paused else ("end of trace; q quits" if source.done else "")
                lines = model.render(width - 1, height, scroll)
            if key in (ord("r"), ord("R")):  # reset: every count and row starts over
                model.reset()
            page = max(height - 4, 1)
            step = {curses.KEY_DOWN: 1, curses.KEY_UP: -1, curses.KEY_NPAGE: page, curses.KEY_PPAGE: -page,
                    curses.KEY_HOME: -10**9}.get(key, 0)
            scroll = max(scroll + step, 0)
