"""Command supervision: a plant ECU acts on a command only while it is fresh and valid.

As a production inverter, engine controller or brake system does, an emulated plant ECU that
declares ``command_reactions`` (``ecus.supervision``) does not act on a command that stopped coming
or fails its checks. The host keeps, per supervised message:

- **valid frames**: those :mod:`hil.frame_check` accepts with the message's values in their DBC
  range (``ranged``): right length, right CRC, a counter that steps;
- **fresh**: the last valid frame is younger than the message's timeout
  (:attr:`hil.network.CompiledMessage.timeout_ns`: ``GenSigTimeoutTime``, default 3 cycle times).
  The run's start counts as a valid frame (the DBC start values are the safe ones);
- **back in sync**: once the command was lost, :data:`RESYNC_FRAMES` valid frames in a row, each
  counter the next, must come before it is acted on again (a frame that passes a broken CRC by
  chance does not).

While fresh and valid, the ECU reads the latest valid values, exactly as without supervision. Else it
reads its reaction (:class:`ecus.supervision.Reaction`) and the host notes a
:class:`PlantReaction`: when, why, and when valid commands returned.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from hil.errors import DbcError
from hil.frame_check import REJECTIONS, FrameChecker
from hil.network import Network

#: valid frames in a row, counters stepping by one, before a lost command is acted on again
RESYNC_FRAMES = 2
#: float slack on comparing run times (s)
EPS_S = 1e-9


@dataclass
class PlantReaction:
    """One episode of a plant ECU reacting to a lost command (times in run seconds)."""

    node: str
    message: str
    reaction: str  # the ECU's summary, e.g. "torque ramps to zero"
    start_s: float  # the step at which the ECU stopped acting on the command
    last_valid_s: float  # the step that took the last valid frame before (0.0: none since the start)
    timeout_ms: float
    cause: str  # "silent" (nothing valid arrived) or the most frequent rejection reason
    rejected: dict[str, int] = field(default_factory=dict)  # frames rejected since the last valid one
    end_s: float | None = None  # acting on valid commands again (None: not by the run's end)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


class _Command:
    """One supervised message at one receiver."""

    __slots__ = ("name", "check", "status", "latest", "view", "signals", "timeout_s", "valid", "last_ok_s",
                 "t_prev", "streak", "fresh", "marks", "rejected_since", "episode", "longest_s", "longest_from_s")

    def __init__(self, name: str, checker: FrameChecker, view: dict[str, float], reaction, timeout_s: float) -> None:
        check = checker.by_name[name]
        self.name, self.check, self.status = name, check.check, check.status
        self.latest: dict[str, float] = dict(view)
        self.view, self.signals, self.timeout_s = view, reaction.signals, timeout_s
        self.valid, self.last_ok_s, self.t_prev = True, 0.0, 0.0
        self.streak, self.fresh = 0, False
        self.marks = self._rejections()  # the rejection counts at the last valid step
        self.rejected_since = False  # a frame rejected since ``marks`` was taken (else it is still right)
        self.episode: PlantReaction | None = None
        self.longest_s, self.longest_from_s = 0.0, 0.0  # the longest time without a valid frame, and its start

    def silence(self, end_s: float) -> tuple[float, float]:
        """``(longest silence, its start)`` in s, counting the open one up to ``end_s``."""
        open_s = end_s - self.last_ok_s
        return (open_s, self.last_ok_s) if open_s > self.longest_s else (self.longest_s, self.longest_from_s)

    def _rejections(self) -> dict[str, int]:
        return {reason: self.status[reason] for reason in REJECTIONS.values()}

    def receive(self, data: bytes | bytearray, out: dict) -> int:
        """The receiver check, counting valid frames in sequence (``streak``)."""
        verdict = self.check(data, out)
        if verdict >= 0:
            self.streak = self.streak + 1 if verdict == 0 else 1
            self.fresh = True
        else:
            self.streak = 0
            self.rejected_since = True
        return verdict


class CommandSupervisor:
    """The supervised commands of one host: :meth:`update` before each step of the ECU."""

    def __init__(self, node: str, network: Network, checker: FrameChecker, reactions: Mapping[str, Any],
                 rx_state: dict[str, dict[str, float]]) -> None:
        self.node, self.rx_state = node, rx_state
        self.reactions = dict(reactions)
        self.commands: list[_Command] = []
        self.episodes: list[PlantReaction] = []
        for name, reaction in reactions.items():
            if name not in rx_state:
                raise DbcError(f"{network.path}: {node} reacts to losing {name}, which it does not receive")
            for signal, rule in reaction.signals.items():
                source = getattr(rule, "message", None)
                if signal not in rx_state[name] or (source is not None and rule.signal not in rx_state.get(source, {})):
                    raise DbcError(f"{network.path}: {node}'s reaction to losing {name} uses a signal it does "
                                   f"not receive ({signal})")
            timeout_ns = network.message(name).timeout_ns
            if timeout_ns is None:
                raise DbcError(f"{network.path}: {node} supervises {name}, which has no cycle time or timeout")
            self.commands.append(_Command(name, checker, rx_state[name], reaction, timeout_ns / 1e9))

    def silences(self, end_s: float) -> dict[str, tuple[float, float]]:
        """Each supervised message's longest silence and its start (s) by ``end_s``."""
        return {c.name: c.silence(end_s) for c in self.commands}

    def command(self, name: str) -> _Command:
        return next(c for c in self.commands if c.name == name)

    def update(self, t_s: float) -> None:
        """Decide, for the step at ``t_s``, what the ECU reads of each supervised message."""
        for c in self.commands:
            if c.fresh:
                c.fresh = False
                if c.valid or c.streak >= RESYNC_FRAMES:
                    if t_s - c.last_ok_s > c.longest_s:
                        c.longest_s, c.longest_from_s = t_s - c.last_ok_s, c.last_ok_s
                    c.last_ok_s = t_s
                    if c.rejected_since:
                        c.marks, c.rejected_since = c._rejections(), False
            if t_s - c.last_ok_s < c.timeout_s - EPS_S:
                if not c.valid:
                    c.valid = True
                    assert c.episode is not None
                    c.episode.end_s = t_s
                    c.episode = None
                c.view.update(c.latest)
            else:
                if c.valid:
                    c.valid = False
                    c.episode = self._trip(c, t_s)
                self._react(c, t_s)
            c.t_prev = t_s

    def _trip(self, c: _Command, t_s: float) -> PlantReaction:
        now = c._rejections()
        rejected = {reason: now[reason] - c.marks[reason] for reason in now if now[reason] > c.marks[reason]}
        cause = max(rejected, key=lambda r: rejected[r]) if rejected else "silent"
        episode = PlantReaction(self.node, c.name, self.reactions[c.name].summary, round(t_s, 9),
                                round(c.last_ok_s, 9), round(c.timeout_s * 1e3, 6), cause, rejected)
        self.episodes.append(episode)
        return episode

    def _react(self, c: _Command, t_s: float) -> None:
        dt = t_s - c.t_prev
        view = c.view
        for signal, rule in c.signals.items():
            if hasattr(rule, "rate_per_s"):  # RampTo
                v, target = view[signal], rule.value
                room = math.inf if rule.rate_per_s == math.inf else rule.rate_per_s * dt
                view[signal] = target if abs(target - v) <= room else v + math.copysign(room, target - v)
            else:  # Follow
                view[signal] = self.rx_state[rule.message][rule.signal] * rule.scale


@dataclass
class CommandJudge:
    """A plant ECU's command supervision without its model, for a run without the plant (``hil
    replay``): it receives what the ECU receives and reacts as it would (``command_reactions``), but
    steps no physics and sends nothing. Its host's ``rx_report`` and ``reactions`` judge the DUT."""

    node: str
    period_s: float
    rx: Mapping[str, tuple[str, ...]]
    command_reactions: Mapping[str, Any]
    tx: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    def step(self, t_s: float, rx: Mapping[str, Any]) -> dict:
        return {}


def command_judges(plant: Any, dut: str, network: Network) -> list[CommandJudge]:
    """A :class:`CommandJudge` for each ECU of ``plant`` that supervises a message ``dut`` sends."""
    out = []
    for ecu in plant:
        reactions = {name: r for name, r in (getattr(ecu, "command_reactions", None) or {}).items()
                     if dut in network.message(name).senders}
        if reactions:
            out.append(CommandJudge(ecu.node, ecu.period_s, dict(ecu.rx), reactions))
    return out
