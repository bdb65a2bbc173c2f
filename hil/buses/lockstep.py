"""The in-process lockstep bus: a ``can.BusABC`` whose channel belongs to a run.

Frames sent wait in the channel until the runtime calls
:meth:`LockstepChannel.deliver` at the next activation instant (later in the
tick when a node with a larger phase is due, else at the start of the next
tick), so a receiver never sees a frame at the instant it was sent, like a
real bus. Each endpoint states
the identifiers it accepts (its acceptance filter); a sender does not
receive its own frames. No module globals: two runs never share a channel.

The channel carries frames as :data:`Frame` tuples, not ``can.Message``
objects: a frame sent with :meth:`LockstepBus.send_frame` (the runtime's fast
path) becomes a ``can.Message`` only for whoever asks for one (a tap,
``recv``, ``drain``); :meth:`LockstepBus.drain_frames` hands the tuples over.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable
from typing import Any

import can

from hil.runtime.clock import Clock

Listener = Callable[[can.Message], None]
#: one frame on the channel: ``(frame_id, data, sender, is_extended_id, sent)``; ``sent`` is the
#: ``can.Message`` it was sent as, or the send time (ns) of a frame sent with ``send_frame``
Frame = tuple
#: ``tap(timestamp_s, frame_id, is_extended_id, data)``: a frame without a ``can.Message``
FrameTap = Callable[[float, int, bool, bytes], None]


class LockstepChannel:
    """One virtual CAN segment: its endpoints, its pending frames and its taps."""

    def __init__(self, clock: Clock, name: str = "can0") -> None:
        self.clock = clock
        self.name = name
        self._pending: list[Frame] = []
        self._routes: dict[int, list[tuple[LockstepBus, Callable]]] = {}  # frame id -> (endpoint, queue.append)
        self._promiscuous: list[tuple[LockstepBus, Callable]] = []
        self._taps: list[Listener] = []
        self._frame_taps: list[FrameTap] = []
        self.frames = 0
        self.timing_model: Any = None  # a hil.buses.wire_timing.BusTimingModel, when the run models the wire
        self.frames_late = 0      # frames the modelled bus finished only after they were delivered
        self._delivered_at: dict[int, int] = {}  # modelled frame seq -> the instant it was delivered (ns)

    def connect(self, name: str, rx_ids: Iterable[int] | None = None) -> LockstepBus:
        """A new endpoint; ``rx_ids=None`` receives every frame."""
        return LockstepBus(self, name, rx_ids)

    def _attach(self, bus: LockstepBus, queue: deque, rx_ids: Iterable[int] | None) -> None:
        route = (bus, queue.append)
        if rx_ids is None:
            self._promiscuous.append(route)
            for routes in self._routes.values():
                routes.append(route)
        else:
            for frame_id in rx_ids:
                self._routes.setdefault(frame_id, list(self._promiscuous)).append(route)

    def _detach(self, bus: LockstepBus) -> None:
        self._promiscuous = [r for r in self._promiscuous if r[0] is not bus]
        for frame_id, routes in self._routes.items():
            self._routes[frame_id] = [r for r in routes if r[0] is not bus]

    def add_tap(self, listener: Listener) -> None:
        """Call ``listener(msg)`` for every frame, in bus order, when it is delivered."""
        self._taps.append(listener)

    def add_frame_tap(self, tap: FrameTap) -> None:
        """Call ``tap(timestamp_s, frame_id, is_extended_id, data)`` for every frame, in bus order, when it
        is delivered: :meth:`add_tap` without a ``can.Message`` (a log writer's fast path)."""
        self._frame_taps.append(tap)

    def message(self, frame: Frame) -> can.Message:
        """The ``can.Message`` of a frame: the one it was sent as, or a new one stamped with its send time."""
        sent = frame[4]
        if sent.__class__ is int:
            # positional (a third faster than keywords): timestamp, arbitration_id, is_extended_id,
            # is_remote_frame, is_error_frame, channel, dlc (None: from data), data
            return can.Message(sent / 1e9, frame[0], frame[3], False, False, self.name, None, frame[1])
        return sent

    def deliver(self, at_ns: int | None = None) -> int:
        """Hand the frames sent since the last call to their receivers (first moving the clock to
        ``at_ns``, if given); returns their number."""
        if at_ns is not None:
            self.clock.set_ns(at_ns)  # type: ignore[attr-defined]
        pending, self._pending = self._pending, []
        if self.timing_model is not None:
            self._model_wire(pending, self.clock.now_ns())
        elif not pending:
            return 0
        routes, promiscuous, taps, message = self._routes, self._promiscuous, self._taps, self.message
        frame_taps = self._frame_taps
        for frame in pending:
            sender = frame[2]
            for receiver, put in routes.get(frame[0], promiscuous):
                if receiver is not sender:
                    put(frame)
            if taps:
                msg = message(frame)
                for tap in taps:
                    tap(msg)
            if frame_taps:
                sent = frame[4]
                stamp = sent / 1e9 if sent.__class__ is int else sent.timestamp
                for ftap in frame_taps:
                    ftap(stamp, frame[0], frame[3], frame[1])
        self.frames += len(pending)
        return len(pending)

    def model_wire(self, model) -> None:
        """Time every frame on a modelled wire (``hil.buses.wire_timing.BusTimingModel``).

        Delivery stays at the next activation instant; a frame the modelled bus finishes only after
        that instant (its receivers took it before it could have arrived) is counted in
        ``frames_late`` (an overloaded bus).
        """
        self.timing_model = model

    def _model_wire(self, pending: list[Frame], until_ns: int | None) -> None:
        model, delivered_at = self.timing_model, self._delivered_at
        messages = map(self.message, pending)
        seqs = model.offer((round(m.timestamp * 1e9), m.arbitration_id, m.dlc, m.is_extended_id) for m in messages)
        for seq in seqs:
            delivered_at[seq] = until_ns  # type: ignore[assignment]
        self.frames_late += sum(tx.end_ns > delivered_at.pop(tx.seq) for tx in model.advance(until_ns))

    def finish_model(self) -> None:
        """Run the modelled backlog to the end (after the last tick)."""
        if self.timing_model is not None:
            self._model_wire([], None)


class LockstepBus(can.BusABC):
    """One node's connection to a :class:`LockstepChannel`."""

    def __init__(self, channel: LockstepChannel, name: str = "node",
                 rx_ids: Iterable[int] | None = None, **kwargs) -> None:
        self._lockstep = channel
        self._queue: deque[Frame] = deque()
        self.channel_info = f"lockstep {channel.name} ({name})"
        self._clock = channel.clock
        self._channel_name = channel.name
        channel._attach(self, self._queue, rx_ids)
        super().__init__(channel=channel.name, **kwargs)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Queue ``msg`` for the next tick, stamped with the channel's clock.

        The message object is handed over, not copied: do not change it after sending.
        """
        if self._is_shutdown:
            raise can.CanOperationError(f"{self.channel_info} is shut down")
        msg.timestamp = self._clock.now_ns() / 1e9
        msg.channel = self._channel_name
        self._lockstep._pending.append((msg.arbitration_id, msg.data, self, msg.is_extended_id, msg))

    def send_frame(self, frame_id: int, is_extended_id: bool, data: bytes | bytearray) -> None:
        """:meth:`send` without a ``can.Message`` (one is made only if a tap or a receiver asks for it)."""
        if self._is_shutdown:
            raise can.CanOperationError(f"{self.channel_info} is shut down")
        self._lockstep._pending.append((frame_id, data, self, is_extended_id, self._clock.now_ns()))

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        """The next waiting frame that passes the software filters (lockstep never blocks:
        frames arrive only when the runtime delivers, so an empty queue returns at once)."""
        queue, message = self._queue, self._lockstep.message
        while queue:
            msg = message(queue.popleft())
            if self._matches_filters(msg):
                return msg, True
        return None, True

    def drain_frames(self) -> list[Frame]:
        """Take every frame waiting for this endpoint at once, as :data:`Frame` tuples (the runtime's
        fast path); software filters set with ``set_filters`` apply."""
        queue = self._queue
        if not queue:
            return []
        frames = list(queue)
        queue.clear()
        if self._filters is not None:
            message = self._lockstep.message
            frames = [f for f in frames if self._matches_filters(message(f))]
        return frames

    def drain(self) -> list[can.Message]:
        """Same frames, same order as calling ``recv(0)`` until it returns None (software filters
        apply), taken at once."""
        return list(map(self._lockstep.message, self.drain_frames()))

    def shutdown(self) -> None:
        if self._is_shutdown:
            return
        self._lockstep._detach(self)
        super().shutdown()
