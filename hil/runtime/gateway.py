"""A fault gateway: a bridge between two python-can buses, for a device the bench does not run.

The bench and its ECUs are on one bus (``bench``), the device (an outside HVSC, say) on the
other (``device``). The gateway forwards every frame both ways and passes each through a
:class:`hil.faults.FaultInjector` on the way, as the endpoint of the frame's DBC sender would.
Run time starts at the bench's BENCH_Control Run frame (as for ``hil ecu``), so a spec means
what it means in lockstep. A node fault acts on what crosses the gateway: ``busoff:ECM`` keeps
ECM's frames from the device's side, not from its own. The fault observer sees both sides;
the device is one we cannot look into, so ``detected_ms`` is what its ``HVSC_Status`` frames
report. On an interface that hands a socket its own frames back (udp_multicast) every
forwarded frame comes back once: the gateway skips these echoes.
"""

from __future__ import annotations

import gc
import threading
from collections import Counter
from collections.abc import Callable, Sequence

import can

from hil.errors import HilError
from hil.faults import FaultInjector, FaultSpec
from hil.faults.observer import FaultObserver
from hil.network import Network
from hil.runtime.clock import WallClock
from hil.runtime.processes import START_TIMEOUT_S, StartWatch
from hil.runtime.realtime import normal_priority, realtime_priority
from hil.runtime.schedule import to_ns

#: interfaces whose sockets receive the frames they send themselves
LOOPS_BACK = frozenset({"udp_multicast"})
#: this long without a frame from the bench's side after its start, the bench has stopped
BENCH_SILENT_S = 1.0
#: how long each side's reader blocks before it looks at the stop flag, and the main loop's check period
POLL_S = 0.05


def _key(msg: can.Message) -> tuple[int, bytes]:
    return msg.arbitration_id, bytes(msg.data)


class Side:
    """One bus of the gateway: what it received and forwarded, and the echoes it still expects."""

    def __init__(self, name: str, bus: can.BusABC, loops_back: bool) -> None:
        self.name, self.bus, self.loops_back = name, bus, loops_back
        self.received = self.sent = self.echoes = 0
        self._pending: Counter = Counter()  # (id, data) sent here and not yet heard back

    def send(self, msg: can.Message) -> None:
        """Put a frame on this side (an injector's ``bus.send``)."""
        if self.loops_back:
            self._pending[_key(msg)] += 1
        self.bus.send(msg)
        self.sent += 1

    def is_echo(self, msg: can.Message) -> bool:
        """``msg`` is a frame this gateway sent here, heard back (counted once)."""
        key = _key(msg)
        left = self._pending.get(key, 0)
        if not left:
            return False
        if left == 1:
            del self._pending[key]
        else:
            self._pending[key] = left - 1
        self.echoes += 1
        return True


class Gateway:
    """Forwards every frame between ``bench`` and ``device`` through the faults ``specs``."""

    def __init__(self, network: Network, bench: Side, device: Side, specs: Sequence[FaultSpec],
                 clock: WallClock | None = None, inputs: Sequence[str] | None = None) -> None:
        """``inputs``: the messages the device (an HVSC) receives, which its DiagCodes index
        (:mod:`hil.diag`; default the DBC's list)."""
        self.bench, self.device = bench, device
        self.clock = clock or WallClock()
        self.injector = FaultInjector(network, specs)
        self.injector.clock = self.clock
        self.observer = FaultObserver(network, self.injector, status_from_bus=True)
        self.observer.inputs = None if inputs is None else sorted(inputs)
        self._sender = {m.frame_id: m.senders[0] for m in network.by_id.values() if m.senders}
        self._start = StartWatch(network)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.t0_ns: int | None = None  # the bench's tick 0 on our clock, once its Run frame came
        self.last_bench_ns = 0
        self.error: str | None = None
        self.scheduler: str | None = None  # what the OS allowed the forwarding threads

    def run(self, duration_s: float | None = None, until: Callable[[], bool] = lambda: False,
            start_timeout_s: float = START_TIMEOUT_S) -> str:
        """Forward until the bench has been silent ``BENCH_SILENT_S`` after its start, ``duration_s`` of
        run time, or ``until()``; returns why it stopped."""
        self.scheduler = realtime_priority()  # as the ECUs run: the threads inherit it
        gc_was_enabled = gc.isenabled()
        gc.disable()  # a collection would hold every frame in transit
        pumps = [threading.Thread(target=self._pump, args=sides, daemon=True)
                 for sides in ((self.bench, self.device), (self.device, self.bench))]
        for p in pumps:
            p.start()
        begun = self.clock.now_ns()
        try:
            while not (reason := self._stopped(begun, duration_s, until, start_timeout_s)):
                self._stop.wait(POLL_S)
        finally:
            self._stop.set()
            for p in pumps:
                p.join()
            normal_priority()
            if gc_was_enabled:
                gc.enable()
        with self._lock:
            self.injector.finish()
        return reason

    def _stopped(self, begun_ns: int, duration_s: float | None, until: Callable[[], bool],
                 start_timeout_s: float) -> str | None:
        if self.error is not None:
            raise HilError(self.error)
        now, t0 = self.clock.now_ns(), self.t0_ns
        if t0 is None:
            if now - begun_ns > to_ns(start_timeout_s):
                raise HilError(f"no BENCH_Control start frame on the bench's bus within {start_timeout_s:g} s")
        elif duration_s is not None and now - t0 >= to_ns(duration_s):
            return f"{duration_s:g} s run"
        elif now - max(self.last_bench_ns, t0) > to_ns(BENCH_SILENT_S):
            return f"nothing from the bench for {BENCH_SILENT_S:g} s"
        return "stopped" if until() else None

    def _pump(self, src: Side, dst: Side) -> None:
        """One direction: every frame ``src`` receives goes to ``dst`` (a reader thread)."""
        failing = src
        try:
            while not self._stop.is_set():
                failing = src
                msg = src.bus.recv(POLL_S)
                if msg is not None:
                    failing = dst
                    with self._lock:
                        self._take(src, dst, msg)
        except (can.CanError, OSError) as exc:
            self.error = f"gateway: the {failing.name} bus failed: {exc}"
            self._stop.set()
        except Exception as exc:  # a fault kind's bug: stop with its name rather than forward nothing
            self.error = f"gateway: {type(exc).__name__} forwarding to the {dst.name} side: {exc}"
            self._stop.set()

    def _take(self, src: Side, dst: Side, msg: can.Message) -> None:
        if src.is_echo(msg):
            return
        src.received += 1
        now = self.clock.now_ns()
        if src is self.bench:
            self.last_bench_ns = now
            if self.t0_ns is None and (t0 := self._start.t0_ns(msg, now)) is not None:
                self.t0_ns = self.injector.t0_ns = t0
        if self.t0_ns is None:  # before the bench's start no fault is due
            dst.send(msg)
            return
        self.observer(can.Message(timestamp=(now - self.t0_ns) / 1e9, arbitration_id=msg.arbitration_id,
                                  is_extended_id=msg.is_extended_id, data=msg.data, check=False))
        self.injector.send(self._sender.get(msg.arbitration_id, f"0x{msg.arbitration_id:X}"), dst, msg)

    def report(self) -> dict:
        """``faults`` (the observer's block), ``scheduler`` and ``frames`` (per side: received, sent, echoes
        skipped)."""
        return {"faults": self.observer.report(), "scheduler": self.scheduler,
                "frames": {s.name: {"received": s.received, "sent": s.sent, "echoes_skipped": s.echoes}
                           for s in (self.bench, self.device)}}
