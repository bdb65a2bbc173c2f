"""The one receiver check of a frame: length, CRC, alive counter and freshness.

A :class:`MessageCheck` follows one message at one receiver. Its
``check(data, out)`` decodes a payload with the message's compiled codec
(``hil.codec``) and checks it, in this order:

- a wrong length is rejected (``LENGTH_ERROR``), then a CRC that does not match
  (``CRC_ERROR``); neither touches the counter it follows, so the frame
  after a corrupted one shows a gap of 1;
- a value outside its signal's DBC minimum and maximum is rejected (``OUT_OF_RANGE``), only where the
  receiver asks for it (``ranged``: a plant ECU's commands) and only for the signals whose DBC range
  is narrower than their bit field; like a bad CRC it leaves the counter alone;
- a payload cantools cannot decode (a multiplexer value the DBC does not list) is rejected
  (``UNDECODED``; only messages the fast codec does not take);
- a counter equal to the last accepted one is rejected (``STALE``);
- anything else is accepted, and the verdict is the number of frames missing
  between the last accepted counter and this one (0 for the next counter, the
  first frame and a message without a counter).

The counts since the start are in ``status``, one dict per message with the
fields ``STATUS_FIELDS`` (the ECU contract's ``attach_rx_status`` mapping, see
:mod:`hil.ecu`): ``accepted``, ``crc_errors``, ``length_errors``,
``stale_counter``, ``counter_gaps``, ``out_of_range``, ``undecoded``, and for freshness ``cycle_s`` (the DBC
cycle time, 0.0 without one) and ``last_s`` (when a new frame was last
accepted, as :meth:`FrameChecker.stamp` notes it in the receiver's own time).
:func:`silent` is the freshness rule over such times.

So a verdict ``>= 0`` is an accepted frame. A receiver that only needs to know
whether the values are readable (a bus listener) takes every verdict
``>= READABLE`` (accepted or ``STALE``): a repeated counter still carries
intact values. The per-frame work is the codec's decode, two
comparisons, one table lookup (:data:`hil.e2e.COUNTER_STEPS`) and one count.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import can

from hil.codec import CRC_MISMATCH, UNDECODABLE
from hil.e2e import COUNTER_STEPS, NO_COUNTER, REPEATED
from hil.network import CompiledMessage, Network

#: verdicts of a rejected frame: its alive counter repeats the last accepted one; its CRC, its length is wrong;
#: a value is outside its DBC range; cantools cannot decode it (a multiplexer value the DBC does not list)
STALE, CRC_ERROR, LENGTH_ERROR, OUT_OF_RANGE, UNDECODED = -1, -2, -3, -4, -5
#: a verdict ``>= READABLE`` is a frame whose length and CRC check (accepted or stale)
READABLE = STALE
#: the fields of :attr:`MessageCheck.status`
STATUS_FIELDS = ("cycle_s", "last_s", "accepted", "crc_errors", "length_errors", "stale_counter", "counter_gaps",
                 "out_of_range", "undecoded")
#: the status count of each rejecting verdict
REJECTIONS = {STALE: "stale_counter", CRC_ERROR: "crc_errors", LENGTH_ERROR: "length_errors",
              OUT_OF_RANGE: "out_of_range", UNDECODED: "undecoded"}
#: what a frame on a bus is before any message's check (:meth:`FrameChecker.lookup`): none of these is
#: decoded, and none counts as a fault of a message
ERROR_FRAME, REMOTE_FRAME, FD_FRAME, UNKNOWN_ID = "error frame", "remote frame", "FD frame", "unknown id"

__all__ = ["STALE", "CRC_ERROR", "LENGTH_ERROR", "OUT_OF_RANGE", "UNDECODED", "READABLE", "STATUS_FIELDS",
           "REJECTIONS", "ERROR_FRAME", "REMOTE_FRAME", "FD_FRAME", "UNKNOWN_ID", "MessageCheck", "FrameChecker",
           "silent"]


class MessageCheck:
    """The checks of one message's frames at one receiver: ``check(data, out) -> verdict``.

    ``out`` receives the data signals' physical values (whatever the verdict, they are only
    meaningful when it is ``>= READABLE``). ``counter`` is the last accepted alive counter
    (``NO_COUNTER`` before the first and for a message without one)."""

    __slots__ = ("message", "decode", "counter", "status", "ranges", "_seen")

    def __init__(self, message: CompiledMessage, ranged: bool = False) -> None:
        """``ranged``: values outside the DBC's range are rejected (``OUT_OF_RANGE``)."""
        self.message = message
        self.ranges = message.ranged_signals() if ranged else ()
        self.decode = message.codec.decode
        self.counter = NO_COUNTER
        self.status: dict[str, Any] = dict.fromkeys(STATUS_FIELDS, 0)  # counts int, times float
        self.status["cycle_s"] = (message.cycle_time_ns or 0) / 1e9
        self.status["last_s"] = 0.0
        self._seen = 0  # accepted, at the last stamp

    def check(self, data: bytes | bytearray, out: dict) -> int:
        """Decode ``data`` into ``out``, check and count it; the verdict (see the module docstring)."""
        counter = self.decode(data, out)
        status = self.status
        if counter < 0:
            if counter == CRC_MISMATCH:
                status["crc_errors"] += 1
                return CRC_ERROR
            if counter == UNDECODABLE:
                status["undecoded"] += 1
                return UNDECODED
            status["length_errors"] += 1
            return LENGTH_ERROR
        if self.ranges:
            for name, lo, hi in self.ranges:
                if not lo <= out[name] <= hi:
                    status["out_of_range"] += 1
                    return OUT_OF_RANGE
        gap = COUNTER_STEPS[self.counter][counter]
        if gap:
            if gap == REPEATED:
                status["stale_counter"] += 1
                return STALE
            status["counter_gaps"] += gap
        self.counter = counter
        status["accepted"] += 1
        return gap


class FrameChecker:
    """One :class:`MessageCheck` per message of a receiver, by frame id (``checks``), and their totals."""

    def __init__(self, network: Network, names: Iterable[str] | None = None, ranged: Iterable[str] = ()) -> None:
        """``names``: the messages received (default: every message of the DBC); ``ranged``: those
        whose values are checked against the DBC's range."""
        messages = network.messages if names is None else [network.message(n) for n in names]
        ranged = set(ranged)
        self.checks: dict[int, MessageCheck] = {m.frame_id: MessageCheck(m, m.name in ranged) for m in messages}
        self.by_name: dict[str, MessageCheck] = {c.message.name: c for c in self.checks.values()}
        self.by_key: dict[tuple[int, bool], MessageCheck] = {(c.message.frame_id, c.message.is_extended_id): c
                                                             for c in self.checks.values()}

    def lookup(self, msg: can.Message) -> tuple[str | None, MessageCheck | None]:
        """``(kind, check)`` of a frame as a real bus carries it: kind None and the message's check for a
        data frame of a DBC message (id and extended flag match); else ``ERROR_FRAME``, ``REMOTE_FRAME``
        (with the check of its message, if any), ``UNKNOWN_ID``, or ``FD_FRAME`` (an FD frame of a message
        the DBC says is classical, with its check)."""
        if msg.is_error_frame:
            return ERROR_FRAME, None
        check = self.by_key.get((msg.arbitration_id, msg.is_extended_id))
        if msg.is_remote_frame:
            return REMOTE_FRAME, check
        if check is None:
            return UNKNOWN_ID, None
        if msg.is_fd and not check.message.is_fd:
            return FD_FRAME, check
        return None, check

    def total(self, field: str) -> int:
        """One count (a ``STATUS_FIELDS`` name) summed over the messages."""
        return sum(c.status[field] for c in self.checks.values())

    def stamp(self, t_s: float) -> None:
        """Freshness: note ``t_s`` as ``last_s`` of every message with a new frame accepted since the last
        stamp."""
        for check in self.checks.values():
            status = check.status
            if status["accepted"] != check._seen:
                check._seen = status["accepted"]
                status["last_s"] = t_s


def silent(last_s: float | None, now_s: float, cycle_ms: float | None, cycles: float) -> bool:
    """Freshness: nothing since ``last_s`` (s) for more than ``cycles`` cycle times (``cycle_ms``, ms) by
    ``now_s`` (s); never for a message without a cycle time or before its first frame."""
    return cycle_ms is not None and last_s is not None and now_s - last_s > cycles * cycle_ms / 1e3
