"""The verdict on the device under test: the ``dut`` block of every run over a bus.

For each node the run treats as the DUT (the HVSC by default; whatever ``--without`` leaves to an
outside process), from what the plant's receivers saw (:meth:`hil.ecu.EcuHost.rx_report`):

- ``frames_received``: the frames of its messages that reached the plant (the most any one receiver
  of a message saw), and ``rejected``, by reason (:data:`hil.frame_check.REJECTIONS`);
- ``longest_silence``: the longest time a command of it went without a valid frame;
- ``max_above_trace_kph`` (beside the nodes): how far the car went above the cycle's speed;
- ``left``: when and why it said it left (``NODE_Leave``, :mod:`hil.node_leave`; null: it did not);
- ``reactions``: every plant reaction it caused (:class:`hil.supervision.PlantReaction`), each
  ``expected`` when an injected fault explains it, ``stall`` when a machine stall covers its silence,
  ``late_sender`` when the command's sender runs on this bench and missed a deadline over the silence
  (real time: the bench's timing, which the timing block judges);

and ``foreign_senders``: frames of the bench's own messages from another sender (another bench on the
channel; :mod:`hil.own_frames`), one entry per message: ``frames``, ``first_s``, ``last_s``.

The DUT *fails* on rejected frames, a plant reaction or a foreign sender that no injected fault, no
machine stall and no late activation of the bench's own sender explains; ``failures`` says which, one line each, and the CLI then exits with
:data:`DUT_FAILURE`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from hil.frame_check import REJECTIONS
from hil.network import Network

#: the exit code of a run whose device under test failed (1: trace misses or divergence; 2: bad input)
DUT_FAILURE = 3
#: an injected fault explains a plant reaction that starts up to this long after the fault's end (s)
FAULT_EFFECT_S = 1.0
#: a sender's late activation up to this long (s, a tick) before a command's last valid frame explains it
LATE_SLACK_S = 0.01
REASONS = tuple(REJECTIONS.values())


def default_dut(network: Network, without: Sequence[str] = ()) -> list[str]:
    """The nodes a run judges: those left outside, else the HVSC (if the network has one)."""
    return list(without) if without else [n for n in ("HVSC",) if n in network.nodes]


def _fault_messages(network: Network, faults: Iterable[Any]) -> set[str]:
    """The messages whose rejected frames an injected fault explains (its message, or a node's)."""
    out = set()
    for spec in faults:
        target = str(spec.target).partition(".")[0]
        if target in network.by_name:
            out.add(target)
        else:  # a node kind: its messages, or every message for a babbling node
            out |= {m.name for m in network.messages if target in m.senders or spec.kind == "babble"}
    return out


def _expected(reaction: Mapping[str, Any], faults: Iterable[Any]) -> bool:
    start = reaction["start_s"]
    for spec in faults:
        end = spec.end_s if spec.end_s is not None else float("inf")
        if spec.start_s - 1e-9 <= start <= end + FAULT_EFFECT_S:
            return True
    return False


def _flood_expected(entry: Mapping[str, Any], faults: Iterable[Any]) -> bool:
    """An injected babble explains the frames of the identifier it floods, in its window."""
    if entry.get("message") is not None:
        return False
    for spec in faults:
        if spec.kind == "babble" and int(entry["frame_id"], 16) == int(spec.options.get("id", 0)):
            end = spec.end_s if spec.end_s is not None else float("inf")
            if spec.start_s - FAULT_EFFECT_S <= entry["first_s"] and entry["last_s"] <= end + FAULT_EFFECT_S:
                return True
    return False


def _late_sender(reaction: Mapping[str, Any], senders: Iterable[str],
                 misses: Sequence[tuple[str, float, float]]) -> bool:
    """The command's sender ran on this bench and missed a deadline over the silence (``misses``:
    ``(node, due_s, late_s)``): the bench's timing, which its timing block reports, not the DUT's fault."""
    lo, hi = reaction["last_valid_s"] - LATE_SLACK_S, reaction["start_s"]
    senders = set(senders)
    return any(node in senders and due <= hi and due + late >= lo for node, due, late in misses)


def _stalled(reaction: Mapping[str, Any], stalls_s: Sequence[tuple[float, float]]) -> bool:
    lo, hi = reaction["last_valid_s"], reaction["start_s"]
    return any(a <= hi and b >= lo for a, b in stalls_s)


def verdict(network: Network, nodes: Sequence[str], rx_reports: Sequence[Mapping[str, Mapping[str, float]]],
            reactions: Sequence[Mapping[str, Any]], faults: Sequence[Any] = (),
            foreign: Sequence[Mapping[str, Any]] = (), stalls_s: Sequence[tuple[float, float]] | None = None,
            left: Mapping[str, Mapping[str, Any]] | None = None,
            misses: Sequence[tuple[str, float, float]] = ()) -> dict:
    """The ``dut`` block (see the module docstring). ``rx_reports``: each plant host's
    ``rx_report``; ``reactions``: every host's episodes as dicts; ``faults``: the injected specs;
    ``stalls_s``: machine stalls in run seconds (real time); ``left``: the nodes that announced they
    left (:class:`hil.node_leave.LeaveWatch`); ``misses``: the deadline misses of the nodes this bench
    runs, ``(node, due_s, late_s)`` (real time)."""
    explained = _fault_messages(network, faults)
    out: dict[str, Any] = {"nodes": {}, "foreign_senders": list(foreign), "failures": []}
    failures: list[str] = out["failures"]
    for node in nodes:
        sent = [m.name for m in network.messages if node in m.senders]
        seen: dict[str, dict[str, float]] = {}
        for report in rx_reports:
            for name in sent:
                entry = report.get(name)
                if entry is not None and entry["frames"] >= seen.get(name, {"frames": -1})["frames"]:
                    seen[name] = dict(entry)
        rejected = {r: int(sum(e[r] for e in seen.values())) for r in REASONS}
        unexplained = {r: int(sum(e[r] for n, e in seen.items() if n not in explained)) for r in REASONS}
        silences = [(e["longest_silence_s"], e["silence_from_s"], n) for n, e in seen.items() if "longest_silence_s" in e]
        longest = max(silences, default=None)
        caused = []
        for r in reactions:
            if r["message"] in sent:
                caused.append({**r, "expected": _expected(r, faults),
                               "stall": bool(stalls_s) and _stalled(r, stalls_s or ()),
                               "late_sender": _late_sender(r, network.message(r["message"]).senders, misses)})
        out["nodes"][node] = {
            "frames_received": int(sum(e["frames"] for e in seen.values())),
            "rejected": {r: n for r, n in rejected.items() if n},
            "longest_silence": None if longest is None else
            {"s": longest[0], "from_s": longest[1], "message": longest[2]},
            "reactions": caused,
            "left": (left or {}).get(node),
        }
        bad = {r: n for r, n in unexplained.items() if n}
        if bad:
            failures.append(f"{node}: {sum(bad.values())} frame(s) rejected ("
                            + ", ".join(f"{r} {n}" for r, n in bad.items()) + ")")
        for r in caused:
            if not (r["expected"] or r["stall"] or r["late_sender"]):
                failures.append(f"{node}: {r['node']} {r['reaction']} at {r['start_s']:.3f} s ({r['message']} "
                                f"{r['cause']}, last valid at {r['last_valid_s']:.3f} s)")
    out["foreign_senders"] = [{**f, "expected": _flood_expected(f, faults)} for f in foreign]
    unexpected = [f for f in out["foreign_senders"] if not f["expected"]]
    if unexpected:
        failures.append(foreign_line(unexpected))
    out["failed"] = bool(failures)
    return out


def foreign_line(foreign: Sequence[Mapping[str, Any]], named: int = 3) -> str:
    """One failure line for every foreign-sender entry (:mod:`hil.own_frames`): frames, messages
    (the first ``named`` by their first frame), since when."""
    by_first = sorted(foreign, key=lambda f: f["first_s"])
    names = ", ".join(f["message"] or f"id {f['frame_id']}" for f in by_first[:named]) + \
        (", ..." if len(by_first) > named else "")
    own = [f for f in foreign if f["message"] is not None]
    who = "another bench, or a second copy of one of its nodes, is on the channel" if own else \
        "a node babbles, or another network is on the channel"
    what = "message(s) this bench sends" if len(own) == len(foreign) else \
        "identifier(s) the DBC does not define" if not own else "message(s) and identifier(s) not this bench's"
    return (f"foreign sender: {sum(f['frames'] for f in foreign)} frame(s) of {len(foreign)} {what} came from "
            f"another sender, from {by_first[0]['first_s']:.3f} s ({names}): {who}")


def above_trace_kph(history: Mapping[str, Any]) -> float | None:
    """How far the car went above the cycle's speed at worst (km/h; negative: never above), or None
    when the run has no body and driver columns (``VDS.speed_m_per_s``, ``DRIVER.cycle_speed_m_per_s``)."""
    try:
        v, target = history["VDS.speed_m_per_s"], history["DRIVER.cycle_speed_m_per_s"]
    except KeyError:
        return None
    above = np.asarray(v, dtype=float) - np.asarray(target, dtype=float)
    above = above[~np.isnan(above)]  # NaN: a node that ran outside
    return round(float(above.max()) * 3.6, 3) if above.size else None


def summary_lines(dut: Mapping[str, Any]) -> list[str]:
    """The terminal summary: one line per DUT node."""
    lines = []
    for node, v in dut["nodes"].items():
        rejected = ", ".join(f"{r} {n}" for r, n in v["rejected"].items()) or "none"
        silence = v["longest_silence"]
        quiet = "" if silence is None else \
            f"; longest silence {silence['s'] * 1e3:.0f} ms from {silence['from_s']:.3f} s ({silence['message']})"
        gone = "" if not v.get("left") else f"; left at {v['left']['t_s']:.3f} s ({v['left']['reason']})"
        lines.append(f"DUT {node}: {v['frames_received']} frames received, rejected: {rejected}{quiet}; "
                     f"{len(v['reactions'])} plant reaction(s){gone}")
    if dut["foreign_senders"]:
        lines.append(f"foreign senders: {len(dut['foreign_senders'])}")
    return lines
