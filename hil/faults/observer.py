"""What the device under test did about each injected fault: the ``faults`` block of the results.

The DUT is the node that sends ``HVSC_Status`` (``HvscState`` with its value
table, ``DiagCode``). Two views, as on a real bench:

- the controller's own: the DUT is wrapped (:class:`ObservedEcu`) so every
  change of the status it computes is noted at the step it happens, the way a
  measurement over XCP sees an internal variable. That gives ``detected_ms``
  (fault start → first state other than Ready, its ``diag_code`` and its name ``diag``), ``state``
  (the worst state of the episode) and ``entered_ms`` (when it was entered),
  ``diag_codes`` (every code of the episode, named in ``diags``) and ``recovered_s`` (back to
  Ready for good once the fault cleared; ``recovery_ms`` after its end, negative
  when the DUT stopped seeing a fault still active);
- the bus: the first ``HVSC_Status`` frame reporting a state other than Ready
  (``reported_ms``; the message has a 100 ms cycle), and the largest cycle
  speed error the driver reports in ``DRIVER_Status.SpeedError`` from the
  fault's start to 5 s after its end (``max_speed_error_kph``: what the fault
  did to the drive).

A DUT we do not run (an outside HVSC, a device behind ``hil gateway``) has no
internal view: with ``status_from_bus=True`` its changes are those its
``HVSC_Status`` frames report, so ``detected_ms`` is when the bus first shows
a state other than Ready (the 100 ms cycle of that message bounds it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hil.diag import diag_name
from hil.dut import FAULT_EFFECT_S
from hil.faults import FaultInjector
from hil.frame_check import READABLE, FrameChecker
from hil.network import Network

STATUS_MESSAGE, STATE_SIGNAL, DIAG_SIGNAL = "HVSC_Status", "HvscState", "DiagCode"
READY = 1
SPEED_ERROR = ("DRIVER_Status", "SpeedError")
EFFECT_AFTER_S = 5.0


class ObservedEcu:
    """An ECU that notes every change of the ``HVSC_Status`` values it returns; otherwise the ECU itself."""

    def __init__(self, ecu, changes: list) -> None:
        self._ecu, self._changes = ecu, changes
        self.node, self.period_s, self.tx, self.rx = ecu.node, ecu.period_s, ecu.tx, ecu.rx
        self._last = (READY, 0)

    def step(self, t_s: float, rx):
        out = self._ecu.step(t_s, rx)
        status = out.get(STATUS_MESSAGE)
        if status is not None:
            now = (int(status.get(STATE_SIGNAL, READY)), int(status.get(DIAG_SIGNAL, 0)))
            if now != self._last:
                self._last = now
                self._changes.append((t_s, *now))
        return out

    def __getattr__(self, name):  # snapshot, attach_rx_status, ...: the ECU's own, if it has them
        return getattr(self._ecu, name)


class FaultObserver:
    """Watches the DUT and the bus during a run with faults; ``report()`` gives one entry per fault."""

    def __init__(self, network: Network, injector: FaultInjector, status_from_bus: bool = False) -> None:
        self.network, self.injector, self.status_from_bus = network, injector, status_from_bus
        self.changes: list[tuple[float, int, int]] = []      # controller: (t, state, diag)
        self.bus_status: list[tuple[float, int, int]] = []   # bus: HVSC_Status frames (t, state, diag)
        self.speed_error: list[tuple[float, float]] = []
        self._watch = {check.message.frame_id: (check.message.name, check.check) for check in FrameChecker(
            network, [n for n in (STATUS_MESSAGE, SPEED_ERROR[0]) if n in network.by_name]).checks.values()}
        status = network.by_name.get(STATUS_MESSAGE)
        self.state_names: Mapping[int, str] = dict(status.signal_info[STATE_SIGNAL].choices) if status else {}
        self.inputs: list[str] | None = None

    def wrap(self, ecus: Sequence) -> list:
        """The ECUs with the DUT (the sender of ``HVSC_Status``) observed."""
        dut = self.network.by_name[STATUS_MESSAGE].senders if STATUS_MESSAGE in self.network.by_name else ()
        observed = [e for e in ecus if e.node in dut and STATUS_MESSAGE in e.tx]
        if observed:
            self.inputs = sorted(observed[0].rx)  # what the DUT's DiagCode indexes (hil.diag)
        return [ObservedEcu(e, self.changes) if e in observed else e for e in ecus]

    def __call__(self, msg) -> None:
        """A bus listener (frame timestamps in run time); error and remote frames are no message's."""
        if msg.is_error_frame or msg.is_remote_frame:
            return
        watched = self._watch.get(msg.arbitration_id)
        if watched is None:
            return
        name, check = watched
        values: dict[str, float] = {}
        if check(bytes(msg.data), values) < READABLE:  # a repeated counter still reports its values
            return
        if name == STATUS_MESSAGE:
            status = (msg.timestamp, int(values[STATE_SIGNAL]), int(values[DIAG_SIGNAL]))
            self.bus_status.append(status)
            if self.status_from_bus and status[1:] != (self.changes[-1][1:] if self.changes else (READY, 0)):
                self.changes.append(status)
        else:
            self.speed_error.append((msg.timestamp, values[SPEED_ERROR[1]]))

    @staticmethod
    def _plant_reactions(spec, reactions: Sequence[Mapping]) -> list[dict]:
        """What the plant did about the fault: each reaction that started in its window, with
        ``after_ms`` from the fault's start."""
        end = spec.end_s if spec.end_s is not None else float("inf")
        return [{"node": r["node"], "message": r["message"], "reaction": r["reaction"], "cause": r["cause"],
                 "after_ms": round((r["start_s"] - spec.start_s) * 1e3, 3), "start_s": r["start_s"],
                 "end_s": r["end_s"]}
                for r in reactions if spec.start_s - 1e-9 <= r["start_s"] <= end + FAULT_EFFECT_S]

    def _name(self, state: int) -> str:
        return self.state_names.get(state, str(state))

    def _recovery(self, t_det: float, clear_s: float) -> float | None:
        """The return to Ready after ``t_det`` that lasts past ``clear_s`` (it may come before: a fault
        the DUT stops seeing, frames it takes for fresh again)."""
        back = None
        for t, s, _ in self.changes:
            if t <= t_det:
                continue
            if s == READY and back is None:
                back = t
            elif s != READY and (back is None or t < clear_s - 1e-9):
                back = None
            elif s != READY:
                break
        return back

    def report(self, reactions: Sequence[Mapping] = ()) -> list[dict]:
        """One entry per fault; ``reactions``: the plant's reactions to lost commands (``hil.dut``), of
        which each entry lists those starting in the fault's window (``plant_reactions``)."""
        out = []
        for active in self.injector.faults:
            spec = active.spec
            entry = {"fault": str(spec), "kind": spec.kind, "target": spec.target, "start_s": spec.start_s,
                     "end_s": spec.end_s, "frames_affected": active.frames_affected}
            detected = next(((t, s, d) for t, s, d in self.changes if t >= spec.start_s - 1e-9 and s != READY), None)
            entry.update(detected_ms=None, diag_code=None, diag=None, state=self._name(READY), entered_ms=None,
                         diag_codes=[], diags=[], reported_ms=None, recovered_s=None, recovery_ms=None)
            if detected is not None:
                t_det, _, diag = detected
                clear_s = max(t_det, spec.end_s if spec.end_s is not None else spec.start_s)
                back = self._recovery(t_det, clear_s)
                episode = [(t, s, d) for t, s, d in self.changes if t_det <= t and (back is None or t < back)]
                worst = max(s for _, s, _ in episode)
                t_worst = next(t for t, s, _ in episode if s == worst)
                codes = list(dict.fromkeys(d for _, _, d in episode if d))
                entry.update(detected_ms=round((t_det - spec.start_s) * 1e3, 3), diag_code=diag,
                             diag=diag_name(self.network, diag, self.inputs),
                             state=self._name(worst), entered_ms=round((t_worst - spec.start_s) * 1e3, 3),
                             diag_codes=codes, diags=[diag_name(self.network, c, self.inputs) for c in codes])
                on_bus = next((t for t, s, _ in self.bus_status if t >= t_det - 1e-9 and s != READY), None)
                if on_bus is not None:
                    entry["reported_ms"] = round((on_bus - spec.start_s) * 1e3, 3)
                if back is not None:
                    entry.update(recovered_s=round(back, 6),
                                 recovery_ms=round((back - clear_s) * 1e3, 3))
            end = (spec.end_s if spec.end_s is not None else spec.start_s) + EFFECT_AFTER_S
            errors = [abs(e) for t, e in self.speed_error if spec.start_s <= t <= end]
            entry["max_speed_error_kph"] = round(max(errors), 3) if errors else None
            entry["plant_reactions"] = self._plant_reactions(spec, reactions)
            out.append(entry)
        return out
