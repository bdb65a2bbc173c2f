"""What ``hil monitor`` shows: per message its latest values, timing and end-to-end health.

:class:`MonitorModel` is pure: ``update(msg)`` takes one frame (its
``timestamp`` in seconds, any epoch: a trace's recorded time or a bus's
receive time), ``render(width, height)`` returns the screen as lines of text.
The curses loop is the ``hil monitor`` command's.

Per message:

- **period** (ms): the mean interval between its last ``window`` arrivals;
  **jitter** (ms): the largest deviation of one of those intervals from the
  DBC cycle time (``GenMsgCycleTime``), or from the mean for a message without
  one. A message whose last frame is older than ``SILENT_CYCLES`` cycle times
  (measured against the newest frame on the bus) is marked ``SILENT``;
- **E2E**: the counter and CRC faults :class:`~hil.traces.decode.FrameDecoder`
  finds (``crc``, ``gap`` frames lost, ``stale``, ``length``), counted since the
  start, the latest one shown with its age;
- the decoded signals, with the DBC's value-table names (``HvscState: Ready``).

A multiplexed message has one row per multiplexer value (``Message1 [Multiplexor=8]``). A frame
matches its message by id and extended flag; error and remote frames, and FD frames of a classical
message, are counted in the header, never decoded; a payload cantools cannot decode is the row's
``undecoded`` fault. ``only`` (globs on message names) hides the other rows; ``single_line`` puts
each row's signals on its own line; :meth:`MonitorModel.reset` starts over. The header names the
HVSC's state and ``DiagCode`` (see :mod:`hil.diag`) and the bus load over the last second at
``bitrate_bps`` (each frame at its classical CAN length, stuff bits at worst: an FD frame's data
phase is faster, so its share is an upper bound).
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from fnmatch import fnmatchcase

import can

from hil.buses.wire_timing import frame_bits
from hil.diag import diag_name
from hil.frame_check import silent
from hil.network import CompiledMessage, Network
from hil.traces.decode import FrameDecoder, units, value_names

#: a message silent for this many of its cycle times is flagged
SILENT_CYCLES = 3.0
#: the bus load is over this last stretch of time (s)
LOAD_WINDOW_S = 1.0
#: the bit rate the load is of, unless told (bit/s)
DEFAULT_BITRATE_BPS = 500_000
#: intervals kept per message for the period and jitter
WINDOW = 50
STATUS_MESSAGE = "HVSC_Status"


def _row_order(item) -> tuple:
    """Rows by id, standard before extended, then by multiplexer value."""
    (fid, extended, mux), _ = item
    return fid, extended, tuple(v for _, v in mux)


def _fmt(value: object) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


@dataclass
class MessageState:
    """What the monitor knows of one message (one multiplexer value of it); times in seconds."""

    message: CompiledMessage
    mux: tuple[tuple[str, float], ...] = ()  # the multiplexer signals' values of this row
    frames: int = 0
    first_s: float | None = None
    last_s: float | None = None
    intervals_s: deque = field(default_factory=lambda: deque(maxlen=WINDOW))
    values: dict[str, float] = field(default_factory=dict)
    counter: int | None = None
    faults: Counter = field(default_factory=Counter)   # kind -> frames ("gap" counts lost frames)
    last_fault: str | None = None
    last_fault_s: float | None = None

    @property
    def label(self) -> str:
        """``Name``, or ``Name [Mux=8]`` for one multiplexer value of it."""
        if not self.mux:
            return self.message.name
        return f"{self.message.name} [" + ", ".join(f"{k}={_fmt(v)}" for k, v in self.mux) + "]"

    @property
    def cycle_ms(self) -> float | None:
        """The DBC cycle time (ms), or None."""
        ns = self.message.cycle_time_ns
        return None if ns is None else ns / 1e6

    @property
    def period_ms(self) -> float | None:
        """Mean interval of the recent arrivals (ms), or None before the second frame."""
        if not self.intervals_s:
            return None
        return 1e3 * sum(self.intervals_s) / len(self.intervals_s)

    @property
    def jitter_ms(self) -> float | None:
        """Largest deviation of a recent interval from the cycle time (else the mean), ms."""
        if not self.intervals_s:
            return None
        ref = self.cycle_ms if self.cycle_ms is not None else self.period_ms
        return max(abs(1e3 * dt - ref) for dt in self.intervals_s)

    def silent(self, now_s: float) -> bool:
        """No frame for ``SILENT_CYCLES`` cycle times before ``now_s`` (s)."""
        return silent(self.last_s, now_s, self.cycle_ms, SILENT_CYCLES)

    def health(self, now_s: float) -> str:
        """``ok``, or the fault counts and the latest fault with its age (s)."""
        if not self.message.has_e2e and not self.faults:
            return "-"
        if not self.faults:
            return "ok"
        counts = " ".join(f"{k} {n}" for k, n in sorted(self.faults.items()))
        return f"{counts} (last {self.last_fault} {now_s - self.last_fault_s:.1f} s ago)"


class MonitorModel:
    """Per-message state of a bus, fed frame by frame, rendered as text lines.

    ``inputs``: the messages the HVSC receives, for naming ``DiagCode`` (default:
    the DBC's, see :mod:`hil.diag`). ``raw``: numbers instead of value-table names.
    """

    def __init__(self, network: Network, inputs: Iterable[str] | None = None, raw: bool = False,
                 source: str = "", only: str | None = None, single_line: bool = False,
                 bitrate_bps: int = DEFAULT_BITRATE_BPS) -> None:
        """``only``: comma-separated globs on message names, the rows shown; ``bitrate_bps``: the bus's
        nominal bit rate, for the load."""
        self.network = network
        self.inputs = None if inputs is None else sorted(inputs)
        self.source = source
        self.names = {} if raw else value_names(network)
        self.units = units(network)
        self.only = [g.strip() for g in only.split(",") if g.strip()] if only else None
        self.single_line, self.bitrate_bps = single_line, bitrate_bps
        self.reset()

    def reset(self) -> None:
        """Forget every frame seen: counts, rows, faults, times."""
        self.decoder = FrameDecoder(self.network)
        self.messages: dict[tuple, MessageState] = {}
        self._bits: deque = deque()  # (t_s, bits) of the last LOAD_WINDOW_S
        self._bits_total = 0
        self.now_s: float | None = None
        self.first_s: float | None = None
        self.note = ""          # a line for the CLI's own news ("end of trace")
        self.alerts: set[int] = set()   # the lines of the last render that show a fault
        self.scroll = 0                 # the row the last render started at

    @property
    def frames(self) -> int:
        return self.decoder.stats.frames

    def update(self, msg: can.Message) -> None:
        """Take one frame (``msg.timestamp`` in s)."""
        t = float(msg.timestamp)
        self.now_s = t if self.now_s is None else max(self.now_s, t)
        self.first_s = t if self.first_s is None else min(self.first_s, t)
        self._count_bits(t, msg)
        d = self.decoder.decode(msg)
        if d is None or d.kind is not None:  # unknown ids, error, remote and mismatched FD frames: counted
            return
        compiled = self.network.lookup(d.frame_id, d.extended)
        assert compiled is not None
        mux = tuple((n, d.values[n]) for n in compiled.multiplexers if n in d.values)
        key = (d.frame_id, d.extended, mux)
        state = self.messages.get(key)
        if state is None:
            if d.fault is not None and d.fault.startswith("undecoded") and compiled.multiplexers:
                key = (d.frame_id, d.extended, ())  # no multiplexer value to file it under: the message's row
                state = self.messages.get(key)
            if state is None:
                state = self.messages[key] = MessageState(compiled, mux)
        if state.last_s is not None:
            state.intervals_s.append(t - state.last_s)
        else:
            state.first_s = t
        state.last_s = t
        state.frames += 1
        if d.values:  # an undecodable payload leaves the last values shown
            state.values = dict(d.values)
        if d.counter is not None:
            state.counter = d.counter
        if d.fault is not None:
            kind, _, n = d.fault.partition(" ")
            kind = kind.rstrip(":")
            state.faults[kind] += int(n) if n.isdigit() else 1
            state.last_fault, state.last_fault_s = d.fault, t

    def _count_bits(self, t: float, msg: can.Message) -> None:
        if msg.is_error_frame:
            return
        bits = frame_bits(0 if msg.is_remote_frame else min(len(msg.data), 8), msg.is_extended_id)
        self._bits.append((t, bits))
        self._bits_total += bits
        while self._bits and self._bits[0][0] < t - LOAD_WINDOW_S:
            self._bits_total -= self._bits.popleft()[1]

    @property
    def bus_load_pct(self) -> float | None:
        """The bits of the frames of the last ``LOAD_WINDOW_S`` over what the bus carries in that time (%);
        None before a second of traffic."""
        if self.now_s is None or self.first_s is None or self.now_s - self.first_s < LOAD_WINDOW_S:
            return None
        return 100.0 * self._bits_total / (self.bitrate_bps * LOAD_WINDOW_S)

    def row(self, name: str, **mux: float) -> MessageState | None:
        """The row of message ``name`` (and, for a multiplexed one, of those multiplexer values), if seen."""
        m = self.network.message(name)
        return self.messages.get((m.frame_id, m.is_extended_id, tuple(mux.items())))

    def shown(self, state: MessageState) -> bool:
        return self.only is None or any(fnmatchcase(state.message.name, g) for g in self.only)

    def _named(self, message: str, signal: str, value: float) -> str:
        if (message, signal) == (STATUS_MESSAGE, "DiagCode"):
            return f"0x{int(value):04X} {diag_name(self.network, int(value), self.inputs)}"
        names = self.names.get((message, signal))
        if names and float(value).is_integer() and int(value) in names:
            return names[int(value)]
        unit = self.units.get((message, signal))
        return _fmt(value) + (f" {unit}" if unit else "")

    def hvsc_line(self) -> str:
        """``HVSC Ready  DiagCode 0x0000 none``, or that no HVSC_Status has arrived."""
        state = self.row(STATUS_MESSAGE) if STATUS_MESSAGE in self.network.by_name else None
        if state is None or "HvscState" not in state.values:
            return "HVSC  (no HVSC_Status yet)"
        hvsc = self._named(STATUS_MESSAGE, "HvscState", state.values["HvscState"])
        code = int(state.values.get("DiagCode", 0))
        guess = "" if self.inputs is not None or code == 0 else " (input named from the DBC; --vehicle for its HVSC)"
        return f"HVSC {hvsc}   DiagCode 0x{code:04X} {diag_name(self.network, code, self.inputs)}{guess}"

    def summary_line(self) -> str:
        """Source, time span (s), frames, messages seen and fault totals."""
        span = 0.0 if self.now_s is None else self.now_s - self.first_s
        n_faults = sum(sum(s.faults.values()) for s in self.messages.values())
        unknown = self.decoder.stats.unknown_ids
        seen = {(k[0], k[1]) for k in self.messages}
        parts = [f"hil monitor {self.source}".rstrip(), f"{span:.1f} s", f"{self.frames} frames",
                 f"{len(seen)}/{len(self.network.by_name)} messages",
                 f"E2E faults {n_faults}" if n_faults else "E2E ok"]
        load = self.bus_load_pct
        if load is not None:
            parts.append(f"load {load:.1f} % of {self.bitrate_bps / 1000:g} kbit/s")
        kinds = self.decoder.stats.kinds
        if kinds:
            parts.append(", ".join(f"{n} {kind}s" for kind, n in sorted(kinds.items())))
        if unknown:
            parts.append(f"{sum(unknown.values())} frames of {len(unknown)} unknown ids")
        return "  |  ".join(parts)

    def table_lines(self, width: int) -> tuple[list[str], set[int]]:
        """One row per message seen (by id) and its signals, wrapped to ``width``; the rows with a fault."""
        now = self.now_s or 0.0
        rows = [(k, s) for k, s in sorted(self.messages.items(), key=_row_order) if self.shown(s)]
        w = max([len(s.label) for _, s in rows] + [7])
        idw = 8 if any(k[1] for k, _ in rows) else 3
        lines = [f"{'ID':>{idw}}  {'Message':<{w}}  {'Frames':>6}  {'Period':>7}  {'DBC':>5}  {'Jitter':>6}  Cnt  E2E"]
        alerts: set[int] = set()
        indent = "     "
        for (fid, extended, _), s in rows:
            period = "-" if s.period_ms is None else f"{s.period_ms:.1f}"
            jitter = "-" if s.jitter_ms is None else f"{s.jitter_ms:.2f}"
            cycle = "-" if s.cycle_ms is None else f"{s.cycle_ms:g}"
            counter = "-" if s.counter is None else f"{s.counter:>3}"
            health = s.health(now) + ("  SILENT" if s.silent(now) else "")
            if s.faults or s.silent(now):
                alerts.add(len(lines))
            ident = f"{fid:08X}" if extended else f"{fid:03X}"
            row = (f"{ident:>{idw}}  {s.label:<{w}}  {s.frames:>6}  {period:>7}  {cycle:>5}  {jitter:>6}  "
                   f"{counter:>3}  {health}")
            cells = [f"{k}: {self._named(s.message.name, k, v)}" for k, v in s.values.items() if k not in dict(s.mux)]
            if self.single_line:
                lines.append(row + ("  " + ", ".join(cells) if cells else ""))
                continue
            lines.append(row)
            line = indent
            for cell in cells:
                if len(line) > len(indent) and len(line) + len(cell) + 2 > width:
                    lines.append(line.rstrip(", "))
                    line = indent
                line += cell + ", "
            if cells:
                lines.append(line.rstrip(", "))
        return lines, alerts

    def render(self, width: int, height: int, scroll: int = 0) -> list[str]:
        """The screen: at most ``height`` lines, each at most ``width`` characters.

        Two header lines (summary, HVSC), the column titles, then the messages from
        row ``scroll``; the last line says how many rows are hidden, if any."""
        self.alerts = set()
        if height <= 0 or width <= 0:
            return []
        head = [self.summary_line(), self.hvsc_line()]
        table, alerts = self.table_lines(width)
        title, rows = table[0], table[1:]
        room = max(height - len(head) - 1 - (1 if self.note else 0), 0)
        scroll = max(0, min(scroll, max(len(rows) - room, 0)))
        shown = rows[scroll:scroll + room]
        hidden = len(rows) - len(shown)
        if hidden and room:
            shown = shown[:-1] + [f"... {hidden + 1} more lines (arrows / PgUp PgDn scroll, q quits)"]
        out = head + [title] + shown + ([self.note] if self.note else [])
        self.alerts = {i - scroll + len(head) for i in alerts if scroll + 1 <= i < scroll + 1 + len(shown)}
        self.scroll = scroll
        return [line[:width] for line in out[:height]]
