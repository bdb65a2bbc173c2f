"""Node phases: when within its period each DBC node is activated (and sends).

A node is activated at ``k * period + phase``; its frames are sent then and
reach every consumer whose activation comes strictly later (in the same
period if the consumer's phase is larger, else in the next one). Lockstep,
the direct path and real time all honour the same phases.

Where a phase comes from:

- **Explicit:** Vector's message attribute ``GenMsgStartDelayTime`` (ms, the
  offset of a message's first send within its cycle). A node activates once
  per period, so its cyclic messages must all carry the same value, or none.
  Only a message's own ``BA_`` line counts: the definition's default is not a
  phase.
- **Computed**, for a node none of whose messages carries it:
  ``COMPUTED_STEP_NS`` (1 ms) after the latest phase of the nodes it reads
  over *forward* edges, 0 if it reads none (so without any explicit phase a
  node's phase is the longest chain of forward edges into it, in ms). An edge
  ``u -> v`` means that ``u`` sends a cyclic message ``v`` receives. Feedback edges are left out, which breaks
  every cycle: an edge into ``HVSC`` or ``DRIVER`` (the controller and its
  driver are at the start of the loop), and an edge to a node listed earlier
  in the DBC's node list (``BU_``: the plant's causal order). So the HVSC is
  at 0, each plant node it commands comes after it, and a plant node comes
  after the plant nodes listed before it that it reads.

Bad values are a :class:`DbcError` naming the message: negative, not below
the message's cycle time, on a message without a cycle time, or unlike the
node's other messages; a computed phase not below the node's cycle time is one
too (give that node explicit values).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hil.errors import DbcError

ATTRIBUTE = "GenMsgStartDelayTime"
#: a computed phase is this long after the latest phase of the nodes the node reads (ns)
COMPUTED_STEP_NS = 1_000_000
#: edges into these nodes are feedback (seen the next period) when phases are computed
LOOP_STARTS = ("HVSC", "DRIVER")


def node_phases(path, nodes: Sequence[str], messages: Sequence) -> dict[str, int]:
    """``{node: phase ns}`` for every node of the DBC (``messages``: its ``CompiledMessage`` s)."""
    explicit = {n: _explicit_phase(path, n, [m for m in messages if n in m.senders and m.cycle_time_ns])
                for n in nodes}
    for m in messages:
        if ATTRIBUTE in m.attributes and not m.cycle_time_ns:
            raise DbcError(f"{path}: message {m.name} has {ATTRIBUTE} but no GenMsgCycleTime")
    return _computed(path, nodes, messages, explicit)


def _explicit_phase(path, node: str, cyclic: Sequence) -> int | None:
    """The node's ``GenMsgStartDelayTime`` in ns, the same on all its cyclic messages, or None if on none."""
    phase, first = None, None
    for m in cyclic:
        value = m.attributes.get(ATTRIBUTE)
        if value is not None:
            ns = _check_delay(path, m, value)
        if first is None:
            phase, first = (None if value is None else ns), m
        elif (value is None) != (phase is None) or (value is not None and ns != phase):
            raise DbcError(f"{path}: message {m.name} has {ATTRIBUTE} {_shown(value)}, but {first.name} of the "
                           f"same node {node} has {_shown(first.attributes.get(ATTRIBUTE))}: a node sends all its "
                           f"cyclic messages at one phase (give them all the same value, or none)")
    return phase


def _check_delay(path, m, value) -> int:
    ns = round(float(value) * 1_000_000)
    if ns < 0 or ns >= m.cycle_time_ns:
        raise DbcError(f"{path}: message {m.name} has {ATTRIBUTE} {value} ms, outside 0 .. "
                       f"{m.cycle_time_ns / 1e6:g} ms (its cycle time, exclusive)")
    return ns


def _shown(value) -> str:
    return "none" if value is None else f"{value} ms"


def _computed(path, nodes: Sequence[str], messages: Sequence, explicit: Mapping[str, int | None]) -> dict[str, int]:
    """Each node's explicit phase, else ``COMPUTED_STEP_NS`` after the latest of its forward senders
    (0 without any; see the module docstring)."""
    order = {n: i for i, n in enumerate(nodes)}
    senders: dict[str, set[str]] = {n: set() for n in nodes}
    for m in messages:
        if not m.cycle_time_ns:
            continue
        for u in m.senders:
            for v in m.receivers:
                if v in senders and u in order and v not in LOOP_STARTS and order[u] < order[v]:
                    senders[v].add(u)
    phases: dict[str, int] = {}
    for n in nodes:  # forward edges go down the node list: a node's senders have their phases already
        own = explicit[n]
        phases[n] = own if own is not None else _check_computed(
            path, n, max((phases[u] + COMPUTED_STEP_NS for u in senders[n]), default=0), messages)
    return phases


def _check_computed(path, node: str, phase_ns: int, messages: Sequence) -> int:
    for m in messages:
        if node in m.senders and m.cycle_time_ns and phase_ns >= m.cycle_time_ns:
            raise DbcError(f"{path}: node {node}'s computed phase {phase_ns / 1e6:g} ms (after the nodes it "
                           f"reads) is not below {m.name}'s cycle time {m.cycle_time_ns / 1e6:g} ms: give its "
                           f"messages a {ATTRIBUTE}")
    return phase_ns
