"""End-to-end latency: from a command frame to the first plant frame that carries its effect.

The DBC says which signal answers which command. The signal attribute
``HilReactionTo`` on a plant signal names the command signal
(``Message.Signal``) whose value the plant signal takes once the plant has
acted on it: ``ECM_Status.EngineTorque`` answers
``HVSC_EngineCmd.EngineTorqueReq``.

A ``ReactionMeter`` watches every frame on the bus, the way a bus analyser
does. It notes each change of a command value. When the answering signal
first changes to that value, it records the time between the two frames.
That is HVSC send → plant receive → plant step → plant send, as the bus saw
it. Two kinds of change are counted but not timed: changes the plant never
follows (a request clamped at a limit), and changes a newer command
overtakes first.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hil.errors import DbcError
from hil.frame_check import READABLE, MessageCheck
from hil.network import Network

ATTRIBUTE = "HilReactionTo"
#: a command change not answered within this time is counted as unanswered
WINDOW_S = 0.2


@dataclass(frozen=True)
class Reaction:
    """``reaction_message.reaction_signal`` takes the value of ``command_message.command_signal``."""

    command_message: str
    command_signal: str
    reaction_message: str
    reaction_signal: str
    tolerance: float  # physical units: half the coarser of the two signals' resolutions


def reactions(network: Network) -> list[Reaction]:
    """The command → reaction pairs the DBC declares with ``HilReactionTo``."""
    found = []
    for message in network.messages:
        for signal in message.signal_info.values():
            target = signal.attributes.get(ATTRIBUTE)
            if not target:
                continue
            cmd_message, _, cmd_signal = str(target).partition(".")
            commanding = network.by_name.get(cmd_message)
            command = commanding.signal_info.get(cmd_signal) if commanding else None
            if command is None:
                raise DbcError(f"{network.path}: {message.name}.{signal.name} has {ATTRIBUTE} "
                               f"{target!r}, which is not a Message.Signal of the DBC")
            found.append(Reaction(cmd_message, cmd_signal, message.name, signal.name,
                                  0.5 * max(abs(command.scale), abs(signal.scale))))
    return found


@dataclass
class _Pair:
    reaction: Reaction
    last_command: float | None = None
    last_reaction: float | None = None
    pending: list[tuple[float, float]] = field(default_factory=list)  # (command time s, value)
    commands_seen: int = 0
    latencies_s: list[float] = field(default_factory=list)
    unanswered: int = 0
    overtaken: int = 0


class ReactionMeter:
    """Feed every frame (``on_frame(msg)``, a python-can listener callable); read ``report()``."""

    def __init__(self, network: Network, pairs: list[Reaction] | None = None) -> None:
        self._checks: dict[int, object] = {}  # frame id -> MessageCheck.check
        self._commands: dict[int, list[_Pair]] = {}
        self._reactions: dict[int, list[_Pair]] = {}
        self.pairs = [_Pair(r) for r in (reactions(network) if pairs is None else pairs)]
        for pair in self.pairs:
            r = pair.reaction
            for name, index in ((r.command_message, self._commands), (r.reaction_message, self._reactions)):
                message = network.message(name)
                if message.frame_id not in self._checks:
                    self._checks[message.frame_id] = MessageCheck(message).check
                index.setdefault(message.frame_id, []).append(pair)

    def __call__(self, msg) -> None:
        if msg.is_error_frame or msg.is_remote_frame:  # no message's frame
            return
        check = self._checks.get(msg.arbitration_id)
        if check is None:
            return
        values: dict[str, float] = {}
        if check(bytes(msg.data), values) < READABLE:  # a repeated counter still carries the values
            return
        t = msg.timestamp
        for pair in self._commands.get(msg.arbitration_id, ()):
            self._command(pair, t, values[pair.reaction.command_signal])
        for pair in self._reactions.get(msg.arbitration_id, ()):
            self._reaction(pair, t, values[pair.reaction.reaction_signal])

    def _command(self, pair: _Pair, t: float, value: float) -> None:
        tol = pair.reaction.tolerance
        pair.commands_seen += 1
        if pair.last_command is not None and abs(value - pair.last_command) <= tol:
            return
        pair.last_command = value
        while pair.pending and t - pair.pending[0][0] > WINDOW_S:
            pair.pending.pop(0)
            pair.unanswered += 1
        pair.pending.append((t, value))

    def _reaction(self, pair: _Pair, t: float, value: float) -> None:
        tol = pair.reaction.tolerance
        if pair.last_reaction is not None and abs(value - pair.last_reaction) <= tol:
            return
        pair.last_reaction = value
        for i in range(len(pair.pending) - 1, -1, -1):
            t_cmd, v_cmd = pair.pending[i]
            if abs(v_cmd - value) <= tol and t - t_cmd <= WINDOW_S:
                pair.latencies_s.append(t - t_cmd)
                pair.overtaken += i
                del pair.pending[:i + 1]
                return

    def report(self) -> dict:
        """Per pair ``"CMD.Sig -> PLANT.Sig"``: events timed, latency p50/p99/max (ms), the rest counted."""
        out = {}
        for pair in self.pairs:
            if not pair.commands_seen:
                continue  # this vehicle does not send the command
            r = pair.reaction
            lat = np.asarray(pair.latencies_s) * 1e3
            entry = {"events": int(lat.size), "unanswered": pair.unanswered + len(pair.pending),
                     "overtaken": pair.overtaken}
            if lat.size:
                entry.update({"p50_ms": round(float(np.percentile(lat, 50)), 3),
                              "p99_ms": round(float(np.percentile(lat, 99)), 3),
                              "max_ms": round(float(lat.max()), 3)})
            out[f"{r.command_message}.{r.command_signal} -> {r.reaction_message}.{r.reaction_signal}"] = entry
        return out
