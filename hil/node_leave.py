"""An ECU run outside the bench says when it leaves: one ``NODE_Leave`` frame (the DBC's one event
message) on SIGTERM, SIGINT or the end of its run, with its node, the reason and its run time.

``hil ecu`` sends it (:func:`leave_frame`); the bench's recorder reads it (:class:`LeaveWatch`) and
the DUT verdict shows, beside the node's silence, that it left, when and why (:mod:`hil.dut`).
A network without the message (another DBC) goes without: nothing is sent, nothing is read.
"""

from __future__ import annotations

import can

from hil.network import Network

LEAVE = "NODE_Leave"
#: ``LeaveReason`` by what ended the ECU's run (the DBC's value table names them too)
END_OF_RUN, SIGTERM, SIGINT = 0, 1, 2


def leave_frame(network: Network, node: str, reason: int, t_s: float) -> can.Message | None:
    """The frame ``node`` sends as it leaves at run time ``t_s`` (s), or None without the message."""
    msg = network.by_name.get(LEAVE)
    if msg is None:
        return None
    ids = {name: raw for raw, name in msg.signal_info["LeavingNode"].choices.items()}
    if node not in ids:
        return None
    data = msg.codec.encode({"LeavingNode": ids[node], "LeaveReason": reason, "LeaveTime": max(t_s, 0.0)}, 0)
    return can.Message(arbitration_id=msg.frame_id, is_extended_id=msg.is_extended_id, data=data, check=False)


class LeaveWatch:
    """A frame listener: ``left`` maps each node that announced it left to ``{"t_s", "reason"}``
    (its run time, the reason's name)."""

    def __init__(self, network: Network) -> None:
        self.message = network.by_name.get(LEAVE)
        self.left: dict[str, dict] = {}
        self._values: dict = {}

    def __call__(self, msg: can.Message) -> None:
        m = self.message
        if m is None or msg.arbitration_id != m.frame_id or m.codec.decode(msg.data, self._values) < 0:
            return
        info = m.signal_info
        node = info["LeavingNode"].choices.get(int(self._values["LeavingNode"]))
        reason = int(self._values["LeaveReason"])
        if node is not None:
            self.left[node] = {"t_s": round(self._values["LeaveTime"], 3),
                               "reason": info["LeaveReason"].choices.get(reason, str(reason))}
