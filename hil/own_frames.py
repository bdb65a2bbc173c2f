"""One bench to a channel: frames of the bench's own messages that another sender put on the bus.

Every frame a real-time process sends is noted in its :class:`SentLog` (:func:`log_sends` on each bus
it opens, beneath the fault injector, so a frame a fault adds counts as the bench's own). The host
of a node watches the frames of the messages that node sends (:class:`OwnWatch`): one the log does
not hold came from someone else, a second bench or a second copy of the node. A bus that shows a
sender its own frames (udp_multicast loops every datagram back to each socket of the group) shows
each once and the log takes it back; a bus that does not (socketcan, python-can's virtual) leaves it
in the log until :data:`SENT_WINDOW` newer frames push it out.

The recorder also counts frames of identifiers the DBC does not define that the process did not
send (:class:`UnknownIds`): a babbling node's flood, say, which a bus without arbitration
(udp_multicast, vcan) lets through without starving anyone.

Before its run starts a real-time bench listens :data:`LISTEN_S` (:func:`listen_for_bench`): another
bench's BENCH_Control, or a frame of a message this bench sends, is then a one-line error and the run
does not start. Another bench that starts later shows in the DUT verdict's ``foreign_senders``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import can

from hil.errors import HilError
from hil.network import Network

#: the sent frames kept for their echo (per process); an echo comes within a tick or two
SENT_WINDOW = 4096
#: before tick 0 a real-time bench listens this long (s): BENCH_Control comes every 100 ms
LISTEN_S = 0.25
BENCH_CONTROL = "BENCH_Control"


class SentLog:
    """The frames this process put on the bus, ``(frame id, payload)`` with their multiplicity."""

    def __init__(self, window: int = SENT_WINDOW) -> None:
        self.window = window
        self._pending: dict[tuple[int, bytes], int] = {}  # insertion order: the oldest first

    def add(self, frame_id: int, data: bytes | bytearray) -> None:
        pending, key = self._pending, (frame_id, bytes(data))
        pending[key] = pending.get(key, 0) + 1
        if len(pending) > self.window:
            del pending[next(iter(pending))]

    def take(self, frame_id: int, data: bytes | bytearray) -> bool:
        """Whether the frame is one this process sent (and not yet seen back); it is then taken."""
        pending, key = self._pending, (frame_id, bytes(data))
        n = pending.get(key)
        if not n:
            return False
        if n == 1:
            del pending[key]
        else:
            pending[key] = n - 1
        return True


def log_sends(bus: can.BusABC, sent: SentLog) -> can.BusABC:
    """``bus`` whose ``send`` first notes the frame in ``sent`` (an instance attribute: receiving,
    the hot path, goes on through the bus's own methods)."""
    send = bus.send

    def logged(msg: can.Message, timeout: float | None = None) -> None:
        sent.add(msg.arbitration_id, msg.data)
        send(msg, timeout)
    bus.send = logged  # type: ignore[method-assign]
    return bus


class OwnWatch:
    """The frames of one node's messages that this process did not send, per message: count, first
    and last time (s, the host's step times, so to its period)."""

    def __init__(self, node: str, sent: SentLog) -> None:
        self.node, self.sent = node, sent
        self.t_s = 0.0  # the host's latest step
        self._foreign: dict[str, list] = {}  # message -> [frame id, frames, first_s, last_s]

    def check(self, name: str, frame_id: int) -> Callable[[bytes, dict], int]:
        """A receive check (the :class:`hil.ecu.EcuHost` contract) for frames of ``name``: never
        accepted (-1), another sender's noted."""
        def check(data: bytes, scratch: dict) -> int:
            if not self.sent.take(frame_id, data):
                entry = self._foreign.get(name)
                if entry is None:
                    self._foreign[name] = [frame_id, 1, self.t_s, self.t_s]
                else:
                    entry[1] += 1
                    entry[3] = self.t_s
            return -1
        return check

    def report(self) -> list[dict]:
        """The DUT verdict's ``foreign_senders`` entries of this node (:mod:`hil.dut`)."""
        return [{"message": name, "frame_id": f"0x{fid:03X}", "node": self.node, "frames": n,
                 "first_s": round(first, 3), "last_s": round(last, 3),
                 "detail": f"{n} frame(s) of {name} (0x{fid:03X}, sent here by {self.node}) from another "
                           f"sender, {first:.3f} s to {last:.3f} s"}
                for name, (fid, n, first, last) in self._foreign.items()]


class UnknownIds:
    """A frame listener for the recorder (frames stamped in run time): frames whose identifier the
    DBC does not define, that this process did not send (a babbling node, another network on the
    channel), per identifier: the DUT verdict's ``foreign_senders`` entries with ``message`` None."""

    def __init__(self, network: Network, sent: SentLog) -> None:
        self.known, self.sent = frozenset(network.by_id), sent
        self._seen: dict[int, list] = {}  # frame id -> [frames, first_s, last_s]

    def __call__(self, msg: can.Message) -> None:
        fid = msg.arbitration_id
        if fid in self.known or msg.is_error_frame or msg.is_remote_frame or self.sent.take(fid, msg.data):
            return
        entry = self._seen.get(fid)
        if entry is None:
            self._seen[fid] = [1, msg.timestamp, msg.timestamp]
        else:
            entry[0] += 1
            entry[2] = msg.timestamp

    def report(self) -> list[dict]:
        return [{"message": None, "frame_id": f"0x{fid:03X}", "node": None, "frames": n,
                 "first_s": round(first, 3), "last_s": round(last, 3),
                 "detail": f"{n} frame(s) of id 0x{fid:03X}, which the DBC does not define, {first:.3f} s to "
                           f"{last:.3f} s"}
                for fid, (n, first, last) in sorted(self._seen.items())]


def listen_for_bench(bus: can.BusABC, network: Network, own_ids: Iterable[int], where: str,
                     clock: Callable[[], float], listen_s: float = LISTEN_S) -> None:
    """Raise :class:`HilError` if ``bus`` carries, within ``listen_s``, another bench's BENCH_Control
    or a frame of one of ``own_ids`` (messages this bench is about to send). ``where``: the bus, for
    the message; ``clock()``: seconds, monotonic."""
    control = network.by_name.get(BENCH_CONTROL)
    watched = set(own_ids) | ({control.frame_id} if control is not None else set())
    deadline = clock() + listen_s
    while (left := deadline - clock()) > 0:
        msg = bus.recv(left)
        if msg is None or msg.arbitration_id not in watched or msg.is_error_frame:
            continue
        name = network.by_id[msg.arbitration_id].name
        what = "another bench's BENCH_Control" if name == BENCH_CONTROL else \
            f"{name}, a message this bench sends, from another sender"
        raise HilError(f"another bench is on {where}: {what} before this run's start; stop it, or run on "
                       "another channel")
