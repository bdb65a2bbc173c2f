"""Fault injection between the ECU hosts and the bus, scheduled in run time and aimed at a message, a signal or a node.

A fault spec is ``KIND:TARGET@START[+DURATION][,key=value...]``; times are
seconds (``300``, ``300s``) or milliseconds (``1500ms``). Without a duration
a drop takes one frame and every other fault lasts to the end of the run.

======================  ===========================  ============================================
kind                    target                       what the bus carries while it is active
======================  ===========================  ============================================
``drop``                message                      nothing (one frame, or every frame of a window)
``delay``               message, ``by=TIME``         each frame ``by`` later (order kept; flushed at the end)
``duplicate``           message                      every frame twice
``corrupt``             message                      frames with a wrong CRC
``freeze``              message                      the alive counter stuck at its last value (CRC valid)
``stuck``               ``Message.Signal``           the signal held (at its value at the start, or ``value=``)
``range``               ``Message.Signal``           the signal out of its DBC range (``value=``, or raw max/min)
``babble``              node, ``id=``, ``rate=``     the node floods ``id`` (default 0x000); every frame of
                                                     lower priority, and the node's own, loses arbitration
``busoff``              node                         nothing from the node, nothing to it; then it recovers
======================  ===========================  ============================================

Specs come from ``hil run --fault SPEC``, a YAML scenario file
(``--scenario FILE``: ``faults:`` a list of spec strings or mappings
``{kind, target, at, for, ...options}``) or pytest (``hil.pytest_plugin``).
A :class:`FaultInjector` wraps each endpoint a runtime opens in a
:class:`FaultyBus` (a ``can.BusABC``), so the same faults work in lockstep and
real time. Its time is the run's: the lockstep virtual clock (deterministic),
or the wall clock from tick 0 in real time.
"""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import can
import yaml

from hil.clock import Clock
from hil.ecu import Connect
from hil.errors import HilError
from hil.network import Network
from hil.schedule import to_ns

ALIASES = {"dup": "duplicate", "crc": "corrupt", "out_of_range": "range", "bus_off": "busoff"}
MESSAGE_KINDS = ("drop", "delay", "duplicate", "corrupt", "freeze")
SIGNAL_KINDS = ("stuck", "range")
NODE_KINDS = ("babble", "busoff")
KINDS = MESSAGE_KINDS + SIGNAL_KINDS + NODE_KINDS
OPTIONS = {"delay": {"by"}, "stuck": {"value"}, "range": {"value"}, "babble": {"id", "rate"}}
BABBLE_RATE_PER_S = 1000.0

_SPEC = re.compile(r"^(?P<kind>[a-z_]+):(?P<target>[^@]+)@(?P<start>[^+,]+)(?:\+(?P<dur>[^,]+))?(?P<opts>(?:,.*)?)$")
_TIME = re.compile(r"^\s*(-?[0-9]*\.?[0-9]+(?:e-?[0-9]+)?)\s*(ms|s)?\s*$")


class FaultSpecError(HilError):
    """A fault spec that cannot be scheduled: the message names the spec and what was expected."""


@dataclass(frozen=True)
class FaultSpec:
    """One scheduled fault (see the module docstring)."""

    kind: str
    target: str
    start_s: float
    duration_s: float | None = None
    options: Mapping[str, float] = field(default_factory=dict)
    text: str = ""

    @property
    def end_s(self) -> float | None:
        """When the fault clears (None: one frame for a drop, the end of the run otherwise)."""
        return None if self.duration_s is None else self.start_s + self.duration_s

    @property
    def message(self) -> str | None:
        return None if self.kind in NODE_KINDS else self.target.partition(".")[0]

    @property
    def signal(self) -> str | None:
        return self.target.partition(".")[2] if self.kind in SIGNAL_KINDS else None

    def __str__(self) -> str:
        return self.text or _format(self)


def _format(spec: FaultSpec) -> str:
    dur = "" if spec.duration_s is None else f"+{spec.duration_s:g}s"
    opts = "".join(f",{k}={v:g}" for k, v in spec.options.items())
    return f"{spec.kind}:{spec.target}@{spec.start_s:g}s{dur}{opts}"


def parse_time_s(text: str, what: str, spec: str) -> float:
    m = _TIME.match(str(text))
    if m is None:
        raise FaultSpecError(f"fault {spec!r}: {what} {text!r} is not a time (expected e.g. 300s, 1.5, 250ms)")
    value = float(m.group(1)) / (1000.0 if m.group(2) == "ms" else 1.0)
    if value < 0:
        raise FaultSpecError(f"fault {spec!r}: negative {what} {text!r} (times count from the start of the run)")
    return value


def _number(text: str, key: str, spec: str) -> float:
    try:
        return float(int(text, 0)) if key == "id" else float(text)
    except ValueError:
        raise FaultSpecError(f"fault {spec!r}: {key}={text!r} is not a number") from None


def parse_fault(text: str, network: Network) -> FaultSpec:
    """Parse and check one spec against the network; errors are :class:`FaultSpecError`."""
    m = _SPEC.match(text.strip())
    if m is None:
        raise FaultSpecError(f"fault {text!r}: expected KIND:TARGET@START[+DURATION][,key=value] "
                             f"(e.g. drop:ECM_Status@300s+1s)")
    kind = ALIASES.get(m["kind"], m["kind"])
    options: dict[str, float] = {}
    for item in filter(None, m["opts"].split(",")):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in OPTIONS.get(kind, set()):
            allowed = ", ".join(sorted(OPTIONS.get(kind, ()))) or "none"
            raise FaultSpecError(f"fault {text!r}: unknown option {item!r} for {kind} (options: {allowed})")
        options[key] = parse_time_s(value, key, text) if key == "by" else _number(value.strip(), key, text)
    spec = FaultSpec(kind, m["target"].strip(), parse_time_s(m["start"], "start", text),
                     None if m["dur"] is None else parse_time_s(m["dur"], "duration", text), options, text.strip())
    check_fault(spec, network)
    return spec


def check_fault_times(specs: Sequence[FaultSpec], duration_s: float) -> None:
    """Every fault starts before the run ends (``duration_s``, s): one that cannot happen is an error."""
    for spec in specs:
        if spec.start_s >= duration_s:
            raise FaultSpecError(f"fault {str(spec)!r}: starts at {spec.start_s:g} s, but the run ends at "
                                 f"{duration_s:g} s")


def check_fault(spec: FaultSpec, network: Network) -> None:
    """The spec's kind, target and options make sense on this network."""
    where = f"fault {str(spec)!r}"
    if spec.kind not in KINDS:
        raise FaultSpecError(f"{where}: unknown fault kind {spec.kind!r} (expected one of {', '.join(KINDS)})")
    if spec.start_s < 0 or (spec.duration_s is not None and spec.duration_s < 0):
        raise FaultSpecError(f"{where}: negative time (times count from the start of the run)")
    if spec.kind in NODE_KINDS:
        if spec.target not in network.nodes:
            raise FaultSpecError(f"{where}: unknown node {spec.target!r} (nodes: {', '.join(network.nodes)})")
    else:
        name = spec.message
        if name not in network.by_name:
            raise FaultSpecError(f"{where}: unknown message {name!r} (messages: {', '.join(sorted(network.by_name))})")
        msg = network.by_name[name]
        if spec.kind in SIGNAL_KINDS:
            if spec.signal not in msg.signals:
                raise FaultSpecError(f"{where}: expected Message.Signal, {name} has no data signal "
                                     f"{spec.signal!r} (signals: {', '.join(msg.signals)})")
        elif "." in spec.target:
            raise FaultSpecError(f"{where}: {spec.kind} takes a message, not a signal")
        if spec.kind == "corrupt" and msg.codec.layout.crc_byte is None:
            raise FaultSpecError(f"{where}: message {name} has no CRC to corrupt")
        if spec.kind == "freeze" and msg.codec.layout.counter_signal is None:
            raise FaultSpecError(f"{where}: message {name} has no alive counter to freeze")
    if spec.kind == "delay" and spec.options.get("by", 0.0) <= 0.0:
        raise FaultSpecError(f"{where}: a delay needs by=TIME (e.g. by=50ms)")
    if spec.kind == "range":
        _range_raw(spec, network)  # raises when the signal has no out-of-range value


def load_scenario(path: str | Path, network: Network) -> list[FaultSpec]:
    """The faults of a YAML scenario file (``faults:`` specs or mappings); errors name the file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise FaultSpecError(f"{path}: cannot read scenario file: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("faults"), list):
        raise FaultSpecError(f"{path}: expected a mapping with a list 'faults'")
    unknown = sorted(set(data) - {"faults", "description"})
    if unknown:
        raise FaultSpecError(f"{path}: unknown key {unknown[0]!r} (expected faults, description)")
    specs = []
    for i, item in enumerate(data["faults"]):
        try:
            specs.append(parse_fault(_spec_text(item), network))
        except FaultSpecError as exc:
            raise FaultSpecError(f"{path}: faults[{i}]: {exc}") from None
    return specs


def _spec_text(item) -> str:
    if isinstance(item, str):
        return item
    if not isinstance(item, dict) or not {"kind", "target", "at"} <= set(item):
        raise FaultSpecError(f"expected a spec string or a mapping with kind, target, at; got {item!r}")
    rest = {k: v for k, v in item.items() if k not in ("kind", "target", "at", "for")}
    dur = f"+{item['for']}" if "for" in item else ""
    return f"{item['kind']}:{item['target']}@{item['at']}{dur}" + "".join(f",{k}={v}" for k, v in rest.items())


def _range_raw(spec: FaultSpec, network: Network) -> int:
    """The raw value a ``range`` fault writes: ``value=`` encoded, or the field's extreme beyond the DBC range."""
    sig = network.signal(spec.message, spec.signal)
    lo_raw, hi_raw = sig.field_raw
    lo, hi = sig.physical_range
    if "value" in spec.options:
        value = spec.options["value"]
        raw = sig.to_raw(value)
        if lo <= value <= hi or not lo_raw <= raw <= hi_raw:
            raise FaultSpecError(f"fault {str(spec)!r}: value={value:g} must be outside {spec.target}'s range "
                                 f"[{lo:g}, {hi:g}] and fit its {sig.length}-bit field")
        return raw
    for raw in (hi_raw, lo_raw):
        if not lo <= raw * sig.scale + sig.offset <= hi:
            return raw
    raise FaultSpecError(f"fault {str(spec)!r}: {spec.target}'s range [{lo:g}, {hi:g}] covers its whole "
                         f"{sig.length}-bit field; give value=")


@dataclass
class _Active:
    """One fault's run-time state."""

    spec: FaultSpec
    start_ns: int
    end_ns: int | None
    frame_id: int | None = None
    frames_affected: int = 0
    used: bool = False                   # a one-frame drop has taken its frame
    held: deque = field(default_factory=deque)  # delay: (due ns, inner bus, msg)
    value: int | None = None             # stuck / range: the raw value written; freeze: the counter
    last_counter: int | None = None
    flood_ns: int = -1                   # babble: flood emitted up to this time

    def active(self, now_ns: int) -> bool:
        if now_ns < self.start_ns:
            return False
        if self.end_ns is None:
            return not (self.spec.kind == "drop" and self.spec.duration_s is None and self.used)
        return now_ns < self.end_ns


class FaultInjector:
    """Applies a list of faults to every frame sent through the endpoints it wraps."""

    def __init__(self, network: Network, specs: Sequence[FaultSpec]) -> None:
        for spec in specs:
            check_fault(spec, network)
        self.network = network
        self.specs = list(specs)
        self.faults = [_Active(s, to_ns(s.start_s), None if s.end_s is None else to_ns(s.end_s),
                               network.by_name[s.message].frame_id if s.message else None) for s in specs]
        self._by_id: dict[int, list[_Active]] = {}
        for f in self.faults:
            if f.frame_id is not None:
                self._by_id.setdefault(f.frame_id, []).append(f)
            if f.spec.kind == "range":
                f.value = _range_raw(f.spec, network)
        self._node_faults = [f for f in self.faults if f.spec.kind in NODE_KINDS]
        self._delays = [f for f in self.faults if f.spec.kind == "delay"]
        self.clock: Clock | None = None
        self.t0_ns = 0
        self._scheduled: list[tuple[int, can.Message]] = []  # frames to put on the bus at a time

    def schedule_frame(self, t_s: float, msg: can.Message) -> None:
        """Put ``msg`` on the bus at ``t_s`` (through the first endpoint that sends then): test frames."""
        self._scheduled.append((to_ns(t_s), msg))
        self._scheduled.sort(key=lambda item: item[0])

    def wrap(self, connect: Connect, clock: Clock, t0_ns: int = 0) -> Connect:
        """``connect`` whose endpoints pass through the faults; run time is ``clock.now_ns() - t0_ns``."""
        self.clock, self.t0_ns = clock, t0_ns

        def faulty(node: str, rx_ids):
            return FaultyBus(connect(node, rx_ids), node, self)
        return faulty

    def now_ns(self) -> int:
        return self.clock.now_ns() - self.t0_ns

    def offline(self, node: str) -> bool:
        """The node is in bus-off: it neither sends nor receives."""
        now = self.now_ns()
        return any(f.spec.kind == "busoff" and f.spec.target == node and f.active(now) for f in self._node_faults)

    def send(self, node: str, bus: can.BusABC, msg: can.Message) -> None:
        now = self.now_ns()
        while self._scheduled and self._scheduled[0][0] <= now:
            bus.send(self._scheduled.pop(0)[1])
        for f in self._delays:
            self._release(f, now)
        for f in self._node_faults:
            if not f.active(now):
                continue
            if f.spec.kind == "busoff" and f.spec.target == node:
                f.frames_affected += 1
                return
            if f.spec.kind == "babble":
                flood_id = int(f.spec.options.get("id", 0))
                if f.spec.target == node and f.flood_ns < now:
                    self._flood(f, bus, now, flood_id)
                if node == f.spec.target or msg.arbitration_id > flood_id:
                    f.frames_affected += 1
                    return
        faults = self._by_id.get(msg.arbitration_id)
        if faults is None:
            bus.send(msg)
            return
        copies = 1
        for f in faults:
            kind = f.spec.kind
            if kind == "freeze":
                counter = self._counter(msg)
                if not f.active(now):
                    f.last_counter = counter
                    continue
                if f.value is None:
                    f.value = counter if f.last_counter is None else f.last_counter
                msg = self._rewrite(msg, counter=f.value)
            elif kind == "stuck" and f.active(now):
                if f.value is None:
                    f.value = self._stuck_raw(f.spec, msg)
                msg = self._rewrite(msg, signal=(f.spec.signal, f.value))
            elif kind == "range" and f.active(now):
                msg = self._rewrite(msg, signal=(f.spec.signal, f.value))
            elif kind == "corrupt" and f.active(now):
                data = bytearray(msg.data)
                data[self.network.by_name[f.spec.message].codec.layout.crc_byte] ^= 0xFF
                msg = _copy(msg, data)
            elif kind == "duplicate" and f.active(now):
                copies = 2
            elif kind == "drop" and f.active(now):
                f.used = True
                f.frames_affected += 1
                return
            elif kind == "delay" and f.active(now):
                f.held.append((now + to_ns(f.spec.options["by"]), bus, msg))
                f.frames_affected += 1
                return
            else:
                continue
            f.frames_affected += 1
        for i in range(copies):
            bus.send(msg if i == 0 else _copy(msg, msg.data))

    def _release(self, f: _Active, now: int) -> None:
        ended = f.end_ns is not None and now >= f.end_ns
        while f.held and (ended or f.held[0][0] <= now):
            _, bus, msg = f.held.popleft()
            bus.send(msg)

    def _flood(self, f: _Active, bus: can.BusABC, now: int, flood_id: int) -> None:
        """The babbling node's frames from its last flood up to now, at ``rate`` per second."""
        rate = f.spec.options.get("rate", BABBLE_RATE_PER_S)
        since = max(f.flood_ns, f.start_ns)
        n = max(1, round((now - since) * rate / 1e9)) if f.flood_ns >= 0 else 1
        f.flood_ns = now
        for _ in range(n):
            bus.send(can.Message(arbitration_id=flood_id, is_extended_id=flood_id > 0x7FF,
                                 data=b"\xff" * 8, check=False))

    def _counter(self, msg: can.Message) -> int:
        return self.network.by_id[msg.arbitration_id].counter_of(msg.data)

    def _stuck_raw(self, spec: FaultSpec, msg: can.Message) -> int:
        if "value" in spec.options:
            return self.network.signal(spec.message, spec.signal).to_raw(spec.options["value"])
        return int(self.network.message(spec.message).raw_values(msg.data)[spec.signal])

    def _rewrite(self, msg: can.Message, counter: int | None = None, signal: tuple[str, int] | None = None):
        """A copy of ``msg`` with its counter or one raw signal replaced and the CRC made valid again."""
        m = self.network.by_id[msg.arbitration_id]
        raw = {}
        if counter is not None:
            raw[m.codec.layout.counter_signal] = counter
        if signal is not None:
            raw[signal[0]] = signal[1]
        return _copy(msg, m.rewrite(msg.data, raw))

    def finish(self) -> None:
        """After the last tick: frames still held by a delay are lost with the run's end."""
        for f in self._delays:
            f.held.clear()


def _copy(msg: can.Message, data) -> can.Message:
    return can.Message(arbitration_id=msg.arbitration_id, is_extended_id=msg.is_extended_id,
                       data=bytes(data), check=False)


class FaultyBus(can.BusABC):
    """A node's endpoint with the injector between it and the bus it wraps."""

    def __init__(self, inner: can.BusABC, node: str, injector: FaultInjector) -> None:
        self.inner, self.node, self._injector = inner, node, injector
        self.channel_info = f"{inner.channel_info} (faults)"
        super().__init__(channel=getattr(inner, "channel", None))

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self._injector.send(self.node, self.inner, msg)

    def _recv_internal(self, timeout: float | None):
        msg = self.inner.recv(timeout)
        if msg is not None and self._injector.offline(self.node):
            while self.inner.recv(0.0) is not None:
                pass
            return None, True
        return msg, True

    def drain(self) -> list[can.Message]:
        """Every waiting frame (the lockstep fast path), none while the node is in bus-off."""
        frames = self.inner.drain() if hasattr(self.inner, "drain") else list(iter(lambda: self.inner.recv(0.0), None))
        return [] if frames and self._injector.offline(self.node) else frames

    def shutdown(self) -> None:
        if self._is_shutdown:
            return
        self.inner.shutdown()
        super().shutdown()


def fault_specs(texts: Iterable[str], scenarios: Iterable[str | Path], network: Network) -> list[FaultSpec]:
    """``--fault`` specs and ``--scenario`` files, parsed and checked, in that order."""
    specs = [parse_fault(t, network) for t in texts]
    for path in scenarios:
        specs += load_scenario(path, network)
    return specs
