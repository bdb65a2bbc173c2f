"""What a plant ECU does with a command that stopped coming or failed its checks (its safe reaction).

A plant ECU that acts on a command declares, in ``command_reactions``, one :class:`Reaction` per
command message. The bench (``hil.supervision``) decides when the command is fresh and valid; while it
is not, the values the ECU reads for that message are the reaction's, not the last frame's:

- :class:`RampTo`: the signal moves from its last valid value to ``value`` at ``rate_per_s`` (signal
  units per second; ``math.inf``: at once);
- :class:`Follow`: the signal takes another received signal times ``scale`` (the brake fallback);
- any signal not named holds its last valid value.

These are plain data: the ECU's step is the same code whether its inputs are commands or reactions.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class RampTo:
    """Move to ``value`` at ``rate_per_s`` (signal units per s; ``math.inf``: at once)."""

    value: float
    rate_per_s: float

    def describe(self, signal: str, unit: str) -> str:
        rate = "at once" if self.rate_per_s == float("inf") else f"at {self.rate_per_s:g} {unit}/s".rstrip()
        return f"{signal} → {self.value:g} {unit} {rate}".replace("  ", " ")


@dataclass(frozen=True)
class Follow:
    """Take ``message.signal`` × ``scale`` instead."""

    message: str
    signal: str
    scale: float

    def describe(self, signal: str, unit: str) -> str:
        return f"{signal} = {self.message}.{self.signal} × {self.scale:g}"


@dataclass(frozen=True)
class Reaction:
    """An ECU's reaction to one lost command: ``summary`` in a few words, and what each signal does
    (signals not in ``signals`` hold their last valid value)."""

    summary: str
    signals: Mapping[str, RampTo | Follow]


#: a machine's torque falls from its peak to zero in this time when its command is lost (s)
TORQUE_RAMP_S = 0.1


def torque_ramp(signal: str, torque_max_nm: float, summary: str = "torque ramps to zero") -> Reaction:
    """The machines' reaction: ``signal`` ramps to 0 N·m, from the peak in :data:`TORQUE_RAMP_S`."""
    return Reaction(summary, {signal: RampTo(0.0, torque_max_nm / TORQUE_RAMP_S)})
