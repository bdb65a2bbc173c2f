"""Input monitoring of the HVSC: timeouts, E2E errors, ranges and plausibility → Degraded or SafeState.

What a production supervisory controller checks on every input before it
trusts it, and how it reacts:

- **timeout**: no new accepted frame of a message for ``timeout_cycles`` × its
  cycle time (3 × 10 ms for the torque paths) → SafeState;
- **E2E**: CRC, length and repeated-counter errors as the receive layer counts
  them: ``e2e_errors`` of them on one message within its timeout window →
  SafeState, a single one → Degraded; lost frames (counter gaps) → Degraded;
- **range**: a decoded value outside the range the HVSC accepts for it
  (a pedal beyond 0-100 %) → SafeState;
- **plausibility**: a check the HVSC computes itself (reported engine or motor
  torque against what it commanded, a genset's speed against its command, a
  jump of the BMS's SOC, the BMS's limits against the pack's own draw), false
  for ``plausibility_steps`` evaluations in a row → SafeState. A check is
  evaluated only on a fresh frame of its message (a stale one is the
  timeout's business), so for a 100 ms message the steps are its frames.

Freshness and E2E counts come from the host through ``attach_rx_status`` (the
ECU contract in ``hil/ecu.py``); without it (``--no-bus``) only ranges and
plausibility are checked. The HVSC applies the reaction: in SafeState no
propulsion torque is requested, no regeneration, the friction brakes follow
the brake pedal and the engine idles or is off (a genset is asked for no
power). ``HvscState`` and ``DiagCode`` go on the bus in
``HVSC_Status``. The state returns to Ready once every input has been healthy
for ``heal_s``.

``DiagCode`` is DTC-like: the fault class in the high byte, the input in the
low byte (1, 2, ... in the sorted order of the HVSC's received messages;
``INPUT_BRAKE_OVERRIDE`` for the brake-override rule). ``diag_name(code, rx)``
spells it out.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from ecus.params import check_range

READY, DEGRADED, SAFE_STATE = 1, 2, 3
STATE_NAMES = {0: "Init", READY: "Ready", DEGRADED: "Degraded", SAFE_STATE: "SafeState"}

#: fault classes (the high byte of ``DiagCode``)
TIMEOUT, E2E, RANGE, PLAUSIBILITY, LOST_FRAMES, BRAKE_OVERRIDE = 0x10, 0x20, 0x30, 0x40, 0x50, 0x60
CLASS_NAMES = {TIMEOUT: "timeout", E2E: "e2e", RANGE: "range", PLAUSIBILITY: "plausibility",
               LOST_FRAMES: "lost_frames", BRAKE_OVERRIDE: "brake_override"}
DIAG_BRAKE_OVERRIDE = BRAKE_OVERRIDE << 8
#: the range the HVSC accepts for either pedal
PEDAL_RANGE_PCT = (0.0, 100.0)
PEDAL_RANGES = {("DRIVER_Pedals", "AccelPedalPos"): PEDAL_RANGE_PCT, ("DRIVER_Pedals", "BrakePedalPos"): PEDAL_RANGE_PCT}
#: the range the HVSC accepts for the BMS's state of charge
SOC_RANGES = {("BMS_Status", "SOC"): (0.0, 100.0)}
#: the BMS's SOC resolution (``BMS_Status.SOC``, 0.01 %): a report may move by one step on its own
SOC_STEP_PCT = 0.01
#: the internal power of a pack at its peak is at most twice its terminal power (at V_oc/2 half is lost
#: in R_int), so the SOC moves no faster than this many times its peak power over its energy
SOC_RATE_MARGIN = 2.0
#: requests kept for a plausibility check of an answer (the device answers one or two steps later;
#: margin for real time)
REQUEST_HISTORY = 4


@dataclass(frozen=True)
class MonitorParams:
    """The ``monitor`` section of a vehicle file; ``enabled: false`` runs the HVSC blind to input faults."""

    enabled: bool = True
    timeout_cycles: float = 3.0
    e2e_errors: int = 2
    plausibility_steps: int = 3
    heal_s: float = 0.2
    torque_tol_nm: float = 10.0          # reported vs commanded torque: absolute ...
    torque_tol_fraction: float = 0.1     # ... plus this share of the command
    brake_override_pct: float = 5.0      # both pedals beyond this: propulsion torque cut
    # a genset's reported speed vs the commanded one: absolute ... (a genset at its operating point
    # turns at the commanded speed; 150 rpm covers the 1 rpm frame steps and a speed controller's
    # settling) ... plus this share of the command
    genset_speed_tol_rpm: float = 150.0
    genset_speed_tol_fraction: float = 0.1
    # the fastest the SOC may move (None: SOC_RATE_MARGIN × the pack's peak power over its energy,
    # ``soc_rate_bound_pct_per_s``), so only a report that jumps (a wrong or held value) exceeds it
    soc_rate_max_pct_per_s: float | None = None
    # the pack's own draw (PackVoltage × PackCurrent) beyond the limits the BMS states, by more than this
    # absolute ... (the limits move with the SOC between 100 ms reports, the HVSC reacts to them a cycle
    # later and a genset's power is decided once a cycle) ... plus this share of the limit
    bms_power_tol_kw: float = 5.0
    bms_power_tol_fraction: float = 0.1

    def __post_init__(self) -> None:
        check_range("timeout_cycles", self.timeout_cycles, lo=1.0)
        check_range("e2e_errors", self.e2e_errors, lo=1)
        check_range("plausibility_steps", self.plausibility_steps, lo=1)
        check_range("heal_s", self.heal_s, lo=0.0)
        check_range("torque_tol_nm", self.torque_tol_nm, lo=0.0)
        check_range("torque_tol_fraction", self.torque_tol_fraction, lo=0.0)
        check_range("brake_override_pct", self.brake_override_pct, lo=0.0, hi=100.0)
        check_range("genset_speed_tol_rpm", self.genset_speed_tol_rpm, lo=0.0)
        check_range("genset_speed_tol_fraction", self.genset_speed_tol_fraction, lo=0.0)
        if self.soc_rate_max_pct_per_s is not None:
            check_range("soc_rate_max_pct_per_s", self.soc_rate_max_pct_per_s, lo=0.0, lo_open=True)
        check_range("bms_power_tol_kw", self.bms_power_tol_kw, lo=0.0)
        check_range("bms_power_tol_fraction", self.bms_power_tol_fraction, lo=0.0)


class Echo:
    """The last few values the HVSC asked of a device, to check what the device reports against them:
    it answers one of them (within the limits it states), give or take a tolerance."""

    def __init__(self, n: int = REQUEST_HISTORY) -> None:
        self.values = [0.0] * n

    def push(self, value: float) -> None:
        self.values.pop(0)
        self.values.append(value)

    def plausible(self, reported: float, tol_abs: float, tol_fraction: float,
                  lo: float = float("-inf"), hi: float = float("inf")) -> bool:
        values = self.values  # clamping is monotone: the clamped extremes are the extremes clamped
        low, high = min(max(min(values), lo), hi), min(max(max(values), lo), hi)
        tol = tol_abs + tol_fraction * max(abs(low), abs(high))
        return low - tol <= reported <= high + tol


def soc_rate_bound_pct_per_s(peak_power_w: float, energy_wh: float) -> float:
    """The fastest a pack's SOC can move (%/s): ``SOC_RATE_MARGIN`` × its peak power over its energy."""
    return SOC_RATE_MARGIN * 100.0 * peak_power_w / (energy_wh * 3600.0)


class SocJump:
    """A jump of the reported SOC: a move faster than ``rate_pct_per_s`` since the reference, the last
    plausible value, timed from when it was first reported (the first report, SOC above 0, the DBC's
    start value, is the first reference). A value reported again does not move the reference's time:
    an input held between a device's reports (the direct path hands one over every tick) moves by a
    report's worth at once. An implausible report leaves the reference where it was, so a held
    wrong value stays implausible."""

    def __init__(self, rate_pct_per_s: float) -> None:
        self.rate = rate_pct_per_s
        self.ref: tuple[float, float] | None = None   # (t_s, SOC %): the reference, when first reported

    def plausible(self, t_s: float, soc_pct: float) -> bool:
        if self.ref is None:
            if soc_pct > 0.0:
                self.ref = t_s, soc_pct
            return True
        t_ref, soc_ref = self.ref
        if soc_pct == soc_ref:
            return True
        ok = abs(soc_pct - soc_ref) <= self.rate * (t_s - t_ref) + SOC_STEP_PCT + 1e-9
        if ok:
            self.ref = t_s, soc_pct
        return ok


def limits_cover_draw(p: MonitorParams, bms_status: Mapping[str, float], bms_limits: Mapping[str, float],
                      previous: Mapping[str, float] | None = None, own_charge_kw: float = 0.0) -> bool:
    """The pack's draw (``PackVoltage`` × ``PackCurrent``, + = discharging) within the limits the BMS states,
    give or take the tolerance. The draw was asked under the ``previous`` report's limits, so the larger
    of the two counts (a limit may fall to 0 between two reports, at the edge of the SOC window).
    ``own_charge_kw``: charge the HVSC itself commanded (a genset's power, decided every 100 ms while
    the motor's draw moves), which explains a charge beyond the limit: the HVSC's doing, not a wrong report."""
    draw_kw = bms_status["PackVoltage"] * bms_status["PackCurrent"] / 1000.0
    key = "DischargePowerLimit" if draw_kw >= 0.0 else "ChargePowerLimit"
    limit_kw = max(bms_limits[key], previous[key]) if previous is not None else bms_limits[key]
    if draw_kw < 0.0:
        limit_kw += own_charge_kw
    return abs(draw_kw) <= limit_kw * (1.0 + p.bms_power_tol_fraction) + p.bms_power_tol_kw


def diag_name(code: int, rx_names: Iterable[str]) -> str:
    """``0x1003`` → ``"timeout ECM_Status"`` for an HVSC receiving ``rx_names``."""
    if code == 0:
        return "none"
    if code == DIAG_BRAKE_OVERRIDE:
        return "brake_override"
    names = sorted(rx_names)
    cls, index = code >> 8, code & 0xFF
    target = names[index - 1] if 0 < index <= len(names) else f"input {index}"
    return f"{CLASS_NAMES.get(cls, hex(cls))} {target}"


class InputMonitor:
    """Evaluate the inputs once per HVSC step; ``state`` and ``diag_code`` say what to do and report."""

    def __init__(self, params: MonitorParams, rx_names: Iterable[str],
                 ranges: Mapping[tuple[str, str], tuple[float, float]] | None = None) -> None:
        self.p = params
        self.index = {name: i + 1 for i, name in enumerate(sorted(rx_names))}
        self.ranges = dict(ranges or {})
        self.status: Mapping[str, Mapping[str, float]] | None = None
        self.state, self.diag_code = READY, 0
        self._last_fault_s = 0.0
        self._counts: dict[str, tuple[float, float]] = {}   # message → (E2E errors, counter gaps) seen
        self._errors_s: dict[str, list[float]] = {n: [] for n in self.index}
        self._implausible: dict[str, int] = {}

    def attach(self, status: Mapping[str, Mapping[str, float]]) -> None:
        self.status = status
        self._counts = {n: self._e2e_counts(s) for n, s in status.items()}

    @staticmethod
    def _e2e_counts(s: Mapping[str, float]) -> tuple[float, float]:
        return s["crc_errors"] + s["length_errors"] + s["stale_counter"], s["counter_gaps"]

    def fresh(self, name: str, t_s: float) -> bool:
        """A new frame of ``name`` was accepted at this step. Before the first frame ``last_s`` is 0, so a
        step at 0 s is fresh only if a frame was accepted. Without frame status every step after the
        first is fresh (the first step's inputs are the DBC's start values, no device's report)."""
        if self.status is None:
            return t_s > 0.0
        s = self.status[name]
        return s["last_s"] == t_s and s["accepted"] > 0

    def _code(self, cls: int, name: str) -> int:
        return (cls << 8) | self.index[name]

    def _findings(self, t_s: float, rx, plausible: Mapping[str, bool]) -> list[tuple[int, int]]:
        """``(severity, diag code)`` of every fault seen at this step, timeouts first."""
        p, found = self.p, []
        if self.status is not None:
            for name, s in self.status.items():
                cycle = s["cycle_s"]
                if cycle > 0.0 and t_s - s["last_s"] >= p.timeout_cycles * cycle - 1e-9:
                    found.append((SAFE_STATE, self._code(TIMEOUT, name)))
            for name, s in self.status.items():
                errors, gaps = self._e2e_counts(s)
                seen_errors, seen_gaps = self._counts[name]
                window = self._errors_s[name]
                if errors == seen_errors and gaps == seen_gaps and not window:
                    continue  # nothing new, nothing in the window: no finding (the common step)
                self._counts[name] = errors, gaps
                if errors > seen_errors:
                    window.extend([t_s] * int(errors - seen_errors))
                if window:  # errors older than the timeout leave the window
                    horizon = t_s - p.timeout_cycles * s["cycle_s"] + 1e-9
                    while window and window[0] < horizon:
                        window.pop(0)
                if len(window) >= p.e2e_errors:
                    found.append((SAFE_STATE, self._code(E2E, name)))
                elif errors > seen_errors:
                    found.append((DEGRADED, self._code(E2E, name)))
                if gaps > seen_gaps:
                    found.append((DEGRADED, self._code(LOST_FRAMES, name)))
        for (name, signal), (lo, hi) in self.ranges.items():
            if not lo <= rx[name][signal] <= hi:
                found.append((SAFE_STATE, self._code(RANGE, name)))
        for name, ok in plausible.items():
            n = self._implausible[name] = 0 if ok else self._implausible.get(name, 0) + 1
            if n >= p.plausibility_steps:
                found.append((SAFE_STATE, self._code(PLAUSIBILITY, name)))
        return found

    def check(self, t_s: float, rx, plausible: Mapping[str, bool] = {}) -> int:
        """Update and return ``state``; ``plausible`` maps a message to the HVSC's own check of it."""
        found = self._findings(t_s, rx, plausible)
        if found:
            severity, code = max(found, key=lambda f: f[0])  # the first of the most severe
            self._last_fault_s = t_s
            if severity > self.state or self.diag_code == 0:
                self.state, self.diag_code = severity, code
            elif severity == self.state and all(c != self.diag_code for _, c in found):
                self.diag_code = code  # the latched fault healed, another of the same weight remains
        elif self.state != READY and t_s - self._last_fault_s >= self.p.heal_s - 1e-9:
            self.state, self.diag_code = READY, 0
        return self.state
