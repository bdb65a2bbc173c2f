"""The fault grammar and its validation: ``KIND:TARGET@START[+DURATION][,key=value...]``.

Times are seconds (``300``, ``300s``) or milliseconds (``1500ms``). The kinds, their targets and
options come from the registry (:mod:`hil.faults.registry`); nothing here names a kind.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from hil.errors import HilError
from hil.faults.registry import NODE, REGISTRY, SIGNAL, Option, kind_class
from hil.network import Network

_SPEC = re.compile(r"^(?P<kind>[a-z_]+):(?P<target>[^@]+)@(?P<start>[^+,]+)(?:\+(?P<dur>[^,]+))?(?P<opts>(?:,.*)?)$")
_TIME = re.compile(r"^\s*(-?[0-9]*\.?[0-9]+(?:e-?[0-9]+)?)\s*(ms|s)?\s*$")


class FaultSpecError(HilError):
    """A fault spec that cannot be scheduled: the message names the spec and what was expected."""

    @classmethod
    def of(cls, spec: FaultSpec, what: str) -> FaultSpecError:
        """``fault 'SPEC': what``."""
        return cls(f"fault {str(spec)!r}: {what}")


@dataclass(frozen=True)
class FaultSpec:
    """One scheduled fault: ``kind`` (its canonical name), ``target``, times in s, ``options``."""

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
        cls = REGISTRY.get(self.kind)
        return None if cls is not None and cls.target == NODE else self.target.partition(".")[0]

    @property
    def signal(self) -> str | None:
        cls = REGISTRY.get(self.kind)
        return self.target.partition(".")[2] if cls is not None and cls.target == SIGNAL else None

    def __str__(self) -> str:
        return self.text or _format(self)


def _format(spec: FaultSpec) -> str:
    dur = "" if spec.duration_s is None else f"+{spec.duration_s:g}s"
    opts = "".join(f",{k}={v:g}" for k, v in spec.options.items())
    return f"{spec.kind}:{spec.target}@{spec.start_s:g}s{dur}{opts}"


def parse_time_s(text: str, what: str, spec: str) -> float:
    """A time in s from ``300``, ``300s`` or ``250ms``; ``what`` and ``spec`` name it in errors."""
    m = _TIME.match(str(text))
    if m is None:
        raise FaultSpecError(f"fault {spec!r}: {what} {text!r} is not a time (expected e.g. 300s, 1.5, 250ms)")
    value = float(m.group(1)) / (1000.0 if m.group(2) == "ms" else 1.0)
    if value < 0:
        raise FaultSpecError(f"fault {spec!r}: negative {what} {text!r} (times count from the start of the run)")
    return value


def _parse_number(text: str, key: str, spec: str, convert: Callable[[str], float]) -> float:
    try:
        return convert(text.strip())
    except ValueError:
        raise FaultSpecError(f"fault {spec!r}: {key}={text.strip()!r} is not a number") from None


def time_option(doc: str) -> Option:
    """An option that is a time (``by=50ms``), in s."""
    return Option(parse_time_s, doc)


def number_option(doc: str) -> Option:
    """An option that is a decimal number (``value=150``)."""
    return Option(lambda text, key, spec: _parse_number(text, key, spec, float), doc)


def integer_option(doc: str) -> Option:
    """An option that is an integer, decimal or ``0x`` hex (``id=0x10``), as a float."""
    return Option(lambda text, key, spec: _parse_number(text, key, spec, lambda t: float(int(t, 0))), doc)


def parse_fault(text: str, network: Network) -> FaultSpec:
    """Parse and check one spec against the network; errors are :class:`FaultSpecError`."""
    m = _SPEC.match(text.strip())
    if m is None:
        raise FaultSpecError(f"fault {text!r}: expected KIND:TARGET@START[+DURATION][,key=value] "
                             f"(e.g. drop:ECM_Status@300s+1s)")
    cls = kind_class(m["kind"])
    kind = m["kind"] if cls is None else cls.kind
    options = _parse_options(m["opts"], kind, {} if cls is None else cls.options, text)
    spec = FaultSpec(kind, m["target"].strip(), parse_time_s(m["start"], "start", text),
                     None if m["dur"] is None else parse_time_s(m["dur"], "duration", text), options, text.strip())
    check_fault(spec, network)
    return spec


def _parse_options(opts: str, kind: str, accepted: Mapping[str, Option], text: str) -> dict[str, float]:
    options: dict[str, float] = {}
    for item in filter(None, opts.split(",")):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in accepted:
            allowed = ", ".join(sorted(accepted)) or "none"
            raise FaultSpecError(f"fault {text!r}: unknown option {item!r} for {kind} (options: {allowed})")
        options[key] = accepted[key].parse(value, key, text)
    return options


def check_fault_times(specs: Sequence[FaultSpec], duration_s: float) -> None:
    """Every fault starts before the run ends (``duration_s``, s): one that cannot happen is an error."""
    for spec in specs:
        if spec.start_s >= duration_s:
            raise FaultSpecError(f"fault {str(spec)!r}: starts at {spec.start_s:g} s, but the run ends at "
                                 f"{duration_s:g} s")


def check_fault(spec: FaultSpec, network: Network) -> None:
    """The spec's kind, times and target make sense on this network, then the kind's own checks."""
    cls = REGISTRY.get(spec.kind)
    if cls is None:
        raise FaultSpecError.of(spec, f"unknown fault kind {spec.kind!r} (expected one of {', '.join(REGISTRY)})")
    if spec.start_s < 0 or (spec.duration_s is not None and spec.duration_s < 0):
        raise FaultSpecError.of(spec, "negative time (times count from the start of the run)")
    if cls.target == NODE:
        if spec.target not in network.nodes:
            raise FaultSpecError.of(spec, f"unknown node {spec.target!r} (nodes: {', '.join(network.nodes)})")
    else:
        _check_message_target(spec, cls.target, network)
    cls.check(spec, network)


def _check_message_target(spec: FaultSpec, target: str, network: Network) -> None:
    name = spec.message
    if name not in network.by_name:
        raise FaultSpecError.of(spec, f"unknown message {name!r} (messages: {', '.join(sorted(network.by_name))})")
    msg = network.by_name[name]
    if target == SIGNAL:
        if spec.signal not in msg.signals:
            raise FaultSpecError.of(spec, f"expected Message.Signal, {name} has no data signal "
                                          f"{spec.signal!r} (signals: {', '.join(msg.signals)})")
    elif "." in spec.target:
        raise FaultSpecError.of(spec, f"{spec.kind} takes a message, not a signal")
