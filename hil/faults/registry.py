"""The fault kinds' table and the base class every kind derives from.

A kind is one subclass of :class:`Fault` decorated with :func:`register`: its class attributes
(``kind``, ``aliases``, ``target``, ``options``, ``effect``) are what the grammar, the validation,
the ``--fault`` help and ``docs/faults.md`` read; its instance is the fault at run time, and
:meth:`Fault.apply` is what it does to a frame while it is active.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, ClassVar

import can

from hil.network import Network
from hil.runtime.schedule import to_ns

if TYPE_CHECKING:
    from hil.faults.spec import FaultSpec

MESSAGE, SIGNAL, NODE = "message", "signal", "node"  # what a kind's TARGET names
TARGET_DOCS = {MESSAGE: "message", SIGNAL: "`Message.Signal`", NODE: "node"}


class Outcome(Enum):
    """What a fault did to a frame: nothing, changed it (counted), or took it off the bus (counted)."""

    PASS = "pass"
    CHANGED = "changed"
    TAKEN = "taken"


@dataclass(frozen=True)
class Option:
    """A ``key=value`` a kind accepts: ``parse(value_text, key, spec_text)`` gives the value (s for times)."""

    parse: Callable[[str, str, str], float]
    doc: str


@dataclass
class Frame:
    """A frame ``node`` sends through ``bus`` at run time ``now_ns``; faults may replace ``msg`` or set
    ``copies``."""

    node: str
    bus: can.BusABC
    msg: can.Message
    now_ns: int
    copies: int = 1

    def send(self) -> None:
        for i in range(self.copies):
            self.bus.send(self.msg if i == 0 else copy_msg(self.msg, self.msg.data))


class Fault:
    """One scheduled fault at run time. Subclasses are the kinds; the class attributes describe it."""

    kind: ClassVar[str]                                 # the name in a spec, e.g. "drop"
    aliases: ClassVar[tuple[str, ...]] = ()             # other names the grammar accepts
    target: ClassVar[str] = MESSAGE                     # MESSAGE, SIGNAL or NODE
    options: ClassVar[Mapping[str, Option]] = {}        # the ``key=value`` it accepts
    effect: ClassVar[str]                               # what the bus carries while it is active

    @classmethod
    def check(cls, spec: FaultSpec, network: Network) -> None:
        """Checks beyond the target's existence (raise :class:`FaultSpecError`); default none."""

    @classmethod
    def acts_at(cls, spec: FaultSpec, network: Network) -> frozenset[str] | None:
        """The nodes at whose endpoints it acts, so a run in several processes gives it to theirs:
        a node kind's node, a message's DBC senders; None: every node's (default by the target)."""
        if cls.target == NODE:
            return frozenset({spec.target})
        return frozenset(network.by_name[spec.message].senders)

    def __init__(self, spec: FaultSpec, network: Network) -> None:
        self.spec, self.network = spec, network
        self.start_ns = to_ns(spec.start_s)
        self.end_ns = None if spec.end_s is None else to_ns(spec.end_s)
        self.frame_id = network.by_name[spec.message].frame_id if spec.message else None
        self.frames_affected = 0

    def active(self, now_ns: int) -> bool:
        """Within its window (run time ``now_ns``, ns); without a duration, to the end of the run."""
        return self.start_ns <= now_ns and (self.end_ns is None or now_ns < self.end_ns)

    def apply(self, frame: Frame) -> Outcome:
        """While active: act on a frame of its message (node kinds: on every frame sent)."""
        raise NotImplementedError

    def idle(self, frame: Frame) -> Outcome:
        """While inactive: watch a frame (e.g. remember its counter); default nothing."""
        return Outcome.PASS

    def release(self, now_ns: int) -> None:
        """Before every frame sent: put frames it holds that are due on the bus; default none held."""

    def offline(self, node: str, now_ns: int) -> bool:
        """The fault keeps ``node`` from receiving now; default no."""
        return False

    def finish(self) -> None:
        """After the run's last tick; default nothing."""

    def rewrite(self, msg: can.Message, raw: Mapping[str, int]) -> can.Message:
        """A copy of ``msg`` with the named signals' raw values replaced and the CRC made valid again."""
        return copy_msg(msg, self.network.by_id[msg.arbitration_id].rewrite(msg.data, raw))


REGISTRY: dict[str, type[Fault]] = {}  # kind name -> class, in the order they are listed


def register(cls: type[Fault]) -> type[Fault]:
    """Add a kind to the table (a class decorator); a name or alias already taken is an error."""
    if cls.target not in TARGET_DOCS or not getattr(cls, "kind", "") or not getattr(cls, "effect", ""):
        raise TypeError(f"{cls.__name__}: a fault kind needs kind, effect and a target in {sorted(TARGET_DOCS)}")
    for name in (cls.kind, *cls.aliases):
        if kind_class(name) is not None:
            raise ValueError(f"{cls.__name__}: fault kind {name!r} is already registered")
    REGISTRY[cls.kind] = cls
    return cls


def kind_class(name: str) -> type[Fault] | None:
    """The kind a name or alias stands for (None: no such kind)."""
    if name in REGISTRY:
        return REGISTRY[name]
    return next((cls for cls in REGISTRY.values() if name in cls.aliases), None)


def copy_msg(msg: can.Message, data) -> can.Message:
    """A new frame with ``msg``'s identifier and ``data``."""
    return can.Message(arbitration_id=msg.arbitration_id, is_extended_id=msg.is_extended_id,
                       data=bytes(data), check=False)
