"""What the DUT sent in a replay against what it sent in the recording, per message and signal."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hil.codec import BAD_LENGTH, CRC_MISMATCH
from hil.network import Network


@dataclass
class SignalDiff:
    message: str
    signal: str
    compared: int
    max_abs_error: float
    first_divergence_s: float | None  # recorded time of the first frame outside the tolerance
    recorded: float | None             # the values there
    replayed: float | None

    @property
    def name(self) -> str:
        return f"{self.message}.{self.signal}"


@dataclass
class MessageDiff:
    message: str
    recorded: int
    replayed: int
    signals: list[SignalDiff]

    @property
    def missing(self) -> int:
        return max(0, self.recorded - self.replayed)

    @property
    def extra(self) -> int:
        return max(0, self.replayed - self.recorded)


def _values(network: Network, name: str, payloads: list[bytes]) -> dict[str, np.ndarray]:
    msg = network.message(name)
    cols: dict[str, list[float]] = {s: [] for s in msg.signals}
    for data in payloads:
        out: dict[str, float] = {}
        if msg.codec.decode(data, out) in (BAD_LENGTH, CRC_MISMATCH):
            out = {}
        for s in msg.signals:
            cols[s].append(out.get(s, np.nan))
    return {s: np.asarray(v, dtype=float) for s, v in cols.items()}


def compare(network: Network, recorded: dict[str, list[tuple[float, bytes]]],
            replayed: dict[str, list[tuple[float, bytes]]], tolerance: float = 0.0) -> list[MessageDiff]:
    """Frame k of each message against frame k; a signal diverges where |error| > tolerance (NaN: a bad frame)."""
    report = []
    for name in sorted(set(recorded) | set(replayed)):
        rec, rep = recorded.get(name, []), replayed.get(name, [])
        n = min(len(rec), len(rep))
        a = _values(network, name, [d for _, d in rec[:n]])
        b = _values(network, name, [d for _, d in rep[:n]])
        diffs = []
        for sig in network.message(name).signals:
            err = np.abs(a[sig] - b[sig])
            bad = np.flatnonzero(~(err <= tolerance))  # NaN counts as outside
            first = int(bad[0]) if bad.size else None
            finite = err[np.isfinite(err)]
            diffs.append(SignalDiff(name, sig, n, float(finite.max()) if finite.size else 0.0,
                                    rec[first][0] if first is not None else None,
                                    float(a[sig][first]) if first is not None else None,
                                    float(b[sig][first]) if first is not None else None))
        report.append(MessageDiff(name, len(rec), len(rep), diffs))
    return report


def first_divergence(report: list[MessageDiff]) -> SignalDiff | None:
    diverged = [s for m in report for s in m.signals if s.first_divergence_s is not None]
    return min(diverged, key=lambda s: s.first_divergence_s) if diverged else None


def percentiles_ms(errors_ns: list[int]) -> dict[str, float]:
    if not errors_ns:
        return {}
    e = np.asarray(errors_ns, dtype=float) / 1e6
    return {"p50_ms": round(float(np.percentile(e, 50)), 4), "p99_ms": round(float(np.percentile(e, 99)), 4),
            "max_ms": round(float(e.max()), 4), "frames": int(e.size)}
