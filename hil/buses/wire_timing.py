"""Timing of a classical CAN bus (ISO 11898-1): frame lengths, arbitration, queueing latency.

A pure model: integer nanoseconds, no wall time, no I/O. A frame is
``(ready_ns, arbitration_id, dlc, extended)``: the instant its sender hands it
to the controller, its identifier, its data length in bytes (0..8) and
whether the identifier is 29-bit. One shared bus: whenever it is free, every
frame that is ready takes part in arbitration and the highest priority wins;
a transmission is never pre-empted. Every ready frame competes (as if each
node had a priority-ordered transmit queue); controller FIFO inversion, error
frames and retransmissions are not modelled.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable
from dataclasses import dataclass

Frame = tuple[int, int, int, bool]  # (ready_ns, arbitration_id, dlc, extended)

#: the fastest classical CAN bus (ISO 11898-1), bit/s
MAX_BITRATE_BPS = 1_000_000

_FIXED_BITS = 13  # CRC delimiter 1 + ACK slot 1 + ACK delimiter 1 + EOF 7 + intermission 3
_HEADER_BITS = {False: 34, True: 54}  # SOF, arbitration, control and CRC sequence (stuffable)


def frame_bits(dlc: int, extended: bool, stuffing: str = "worst") -> int:
    """Bits a data frame with ``dlc`` data bytes occupies on the wire, intermission included.

    ``g + 8*dlc + 13 + stuff`` with ``g`` = 34 (11-bit id: SOF 1, id 11, RTR 1, IDE 1, r0 1,
    DLC 4, CRC 15) or 54 (29-bit id: SOF 1, base id 11, SRR 1, IDE 1, id ext 18, RTR 1, r1 1,
    r0 1, DLC 4, CRC 15); 13 = CRC delimiter, ACK slot and delimiter, EOF 7, intermission 3.
    ``stuffing='worst'`` adds the worst-case stuff bits ``(g + 8*dlc - 1) // 4`` over the
    stuffable region SOF..CRC; ``'none'`` adds none. 8 bytes: 111/135 bits (11-bit id),
    131/160 (29-bit). Source: Davis, Burns, Bril, Lukkien, "Controller Area Network (CAN)
    schedulability analysis: refuted, revisited and revised", Real-Time Systems 35 (2007).
    """
    if not 0 <= dlc <= 8:
        raise ValueError(f"classical CAN carries 0..8 data bytes, not {dlc}")
    stuffable = _HEADER_BITS[bool(extended)] + 8 * dlc
    if stuffing == "none":
        return stuffable + _FIXED_BITS
    if stuffing == "worst":
        return stuffable + _FIXED_BITS + (stuffable - 1) // 4
    raise ValueError(f"stuffing must be 'none' or 'worst', not {stuffing!r}")


def frame_time_ns(dlc: int, extended: bool, bitrate_bps: int, stuffing: str = "worst") -> int:
    """Time in ns the frame holds the bus at ``bitrate_bps`` (bit/s), rounded up to whole ns."""
    if bitrate_bps <= 0:
        raise ValueError(f"bitrate must be positive, not {bitrate_bps} bit/s")
    return -(-frame_bits(dlc, extended, stuffing) * 1_000_000_000 // bitrate_bps)


def priority(arbitration_id: int, extended: bool) -> tuple[int, int, int]:
    """Arbitration key, lowest wins: as on the wire, the 11-bit base id first; for equal base
    ids a standard frame beats an extended one (its RTR bit is dominant where the extended
    frame sends a recessive SRR); two extended frames compare their whole 29-bit id."""
    if extended:
        return (arbitration_id >> 18, 1, arbitration_id)
    return (arbitration_id, 0, arbitration_id)


@dataclass(frozen=True)
class Transmission:
    """One frame sent on the bus. ``seq`` numbers frames in the order they were offered
    (0, 1, ... over the model's life); ``end_ns`` is the delivery time (after the intermission)."""

    seq: int
    ready_ns: int
    arbitration_id: int
    dlc: int
    extended: bool
    start_ns: int
    end_ns: int

    @property
    def latency_ns(self) -> int:
        """Queueing plus transmission time: delivery minus ready, in ns."""
        return self.end_ns - self.ready_ns


@dataclass
class LatencyStats:
    """Latency (delivery - ready, ns) of the delivered frames of one identifier."""

    count: int = 0
    max_ns: int = 0
    total_ns: int = 0

    @property
    def mean_ns(self) -> float:
        return self.total_ns / self.count if self.count else 0.0


class BusTimingModel:
    """One CAN segment at ``bitrate_bps``: offer frames, advance the bus, read latencies and load.

    State carries over between calls: frames that could not be sent yet stay in the backlog
    and compete, by priority, with the frames offered later. Causality contract: once
    ``advance(until_ns)`` has run, every frame ready before ``until_ns`` must have been
    offered; frames offered later must have ``ready_ns >= horizon_ns`` (else ValueError).
    """

    def __init__(self, bitrate_bps: int = 500_000, stuffing: str = "worst") -> None:
        frame_time_ns(8, False, bitrate_bps, stuffing)  # validates both
        self.bitrate_bps = bitrate_bps
        self.stuffing = stuffing
        self.busy_ns = 0  # total transmission time of the frames sent so far
        self.free_ns = 0  # when the bus is next free (end of the last transmission)
        self.horizon_ns = 0  # every frame ready before this instant has been offered
        self.latencies: dict[tuple[int, bool], LatencyStats] = {}  # by (arbitration_id, extended)
        self._seq = 0
        self._times: dict[tuple[int, bool], int] = {}
        self._future: list[tuple[int, int, Frame]] = []  # (ready_ns, seq, frame)
        self._ready: list[tuple[tuple[int, int, int], int, Frame]] = []  # (priority, seq, frame)

    def frame_time_ns(self, dlc: int, extended: bool) -> int:
        """Bus time of one frame on this segment, in ns (cached per length and id kind)."""
        key = (dlc, bool(extended))
        t = self._times.get(key)
        if t is None:
            t = self._times[key] = frame_time_ns(dlc, extended, self.bitrate_bps, self.stuffing)
        return t

    def offer(self, frames: Iterable[Frame]) -> list[int]:
        """Queue frames for the bus; returns their sequence numbers (``Transmission.seq``)."""
        seqs = []
        for frame in frames:
            ready_ns, arbitration_id, dlc, extended = frame
            if ready_ns < self.horizon_ns:
                raise ValueError(f"frame {arbitration_id:#x} ready at {ready_ns} ns, before the "
                                 f"horizon {self.horizon_ns} ns already simulated")
            if not 0 <= arbitration_id < (1 << (29 if extended else 11)):
                raise ValueError(f"arbitration id {arbitration_id:#x} out of range")
            self.frame_time_ns(dlc, extended)  # validates dlc
            heapq.heappush(self._future, (ready_ns, self._seq, frame))
            seqs.append(self._seq)
            self._seq += 1
        return seqs

    def advance(self, until_ns: int | None = None) -> list[Transmission]:
        """Run the bus; returns the transmissions decided by this call, in bus order.

        Every arbitration at an instant ``< until_ns`` is decided (its frame may end after
        ``until_ns``); ``None`` sends the whole backlog, as if nothing else were offered.
        """
        sent: list[Transmission] = []
        future, ready = self._future, self._ready
        while future or ready:
            t = self.free_ns if ready else max(self.free_ns, future[0][0])
            if until_ns is not None and t >= until_ns:
                break
            while future and future[0][0] <= t:
                _, seq, frame = heapq.heappop(future)
                heapq.heappush(ready, (priority(frame[1], frame[3]), seq, frame))
            _, seq, (ready_ns, arbitration_id, dlc, extended) = heapq.heappop(ready)
            duration = self.frame_time_ns(dlc, extended)
            tx = Transmission(seq, ready_ns, arbitration_id, dlc, extended, t, t + duration)
            self.free_ns = tx.end_ns
            self.busy_ns += duration
            self.horizon_ns = max(self.horizon_ns, t + 1)
            stats = self.latencies.setdefault((arbitration_id, bool(extended)), LatencyStats())
            stats.count += 1
            stats.total_ns += tx.latency_ns
            stats.max_ns = max(stats.max_ns, tx.latency_ns)
            sent.append(tx)
        if until_ns is not None:
            self.horizon_ns = max(self.horizon_ns, until_ns)
        return sent

    def schedule(self, frames: Iterable[Frame], until_ns: int | None = None) -> list[int | None]:
        """Offer ``frames`` and advance to ``until_ns``; returns each given frame's delivery
        time in ns (possibly after ``until_ns``), or None if it is still in the backlog
        (its Transmission comes from a later ``advance``). ``until_ns=None``: never None."""
        seqs = self.offer(frames)
        done = {tx.seq: tx.end_ns for tx in self.advance(until_ns)}
        return [done.get(seq) for seq in seqs]

    def backlog(self) -> list[Frame]:
        """Frames offered but not yet sent, in the order they were offered."""
        waiting = [(seq, frame) for _, seq, frame in self._future + self._ready]
        return [frame for _, frame in sorted(waiting)]

    def latency(self, arbitration_id: int, extended: bool = False) -> LatencyStats:
        """Latency stats of one identifier (empty if none of its frames was delivered yet)."""
        return self.latencies.get((arbitration_id, extended), LatencyStats())

    def load_pct(self, elapsed_ns: int) -> float:
        """Bus load in %: time spent transmitting over ``elapsed_ns``. Frames decided but
        ending after ``elapsed_ns`` count whole, so an overloaded bus can read above 100."""
        if elapsed_ns <= 0:
            raise ValueError(f"elapsed time must be positive, not {elapsed_ns} ns")
        return 100.0 * self.busy_ns / elapsed_ns
