"""Signals of a trace over time, a PNG (matplotlib, imported on use): one panel per group of
signals (``A+B,C``: A and B overlaid, C below); a signal with a DBC value table is drawn as steps
with its value names as tick labels. Time runs from the trace's first frame (s), so a real-time
trace's epoch stamps do not push the axis to 1.8e9 s."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from datetime import datetime, timezone
from pathlib import Path

import can

from hil.errors import HilError
from hil.network import Network
from hil.traces.decode import FrameDecoder, units, value_names


def panels(spec: str) -> list[list[str]]:
    """``"A+B,C"`` → ``[["A", "B"], ["C"]]``: comma between panels, ``+`` within one."""
    groups = [[n.strip() for n in group.split("+") if n.strip()] for group in spec.split(",")]
    return [g for g in groups if g]


def resolve(network: Network, names: Sequence[str]) -> list[tuple[str, str]]:
    """``Signal`` or ``Message.Signal`` → (message, signal); a name matching nothing or many is an error."""
    out = []
    for name in names:
        msg, _, sig = name.rpartition(".")
        hits = [(m.name, s) for m in network.by_name.values() for s in m.signals
                if s == sig and (not msg or m.name == msg)]
        if not hits:
            raise HilError(f"--signals {name}: no such signal in {network.path.name}")
        if len(hits) > 1:
            raise HilError(f"--signals {name}: in several messages ({', '.join(m for m, _ in hits)}); "
                           f"write Message.{sig}")
        out.append(hits[0])
    return out


#: a first frame stamped after this (s) is wall-clock time since 1970 (2001-09-09): the label gives its date
EPOCH_AFTER_S = 1e9


def collect(frames: Iterable[can.Message], network: Network, wanted: list[tuple[str, str]]):
    """``(series, decoder, start_s)``: ``{(message, signal): (times, values)}`` of the wanted signals, times
    in s from ``start_s``, the trace's first frame (of any id); the decoder has the stats."""
    series = {w: ([], []) for w in wanted}
    by_msg: dict[str, list[str]] = {}
    for m, s in wanted:
        by_msg.setdefault(m, []).append(s)
    decoder = FrameDecoder(network)
    start_s: float | None = None
    for msg in frames:
        if start_s is None:
            start_s = msg.timestamp
        d = decoder.decode(msg)
        if d is None or d.message not in by_msg:
            continue
        for s in by_msg[d.message]:
            if s in d.values:
                t, v = series[d.message, s]
                t.append(d.t_s - start_s)
                v.append(d.values[s])
    return series, decoder, start_s or 0.0


def time_label(start_s: float) -> str:
    """The x axis label for times from a trace's first frame at ``start_s`` (s)."""
    if not start_s:
        return "time [s]"
    when = (datetime.fromtimestamp(start_s, timezone.utc).strftime("%Y-%m-%d %H:%M:%S.%f")[:-3] + " UTC"
            if start_s > EPOCH_AFTER_S else f"{start_s:.6f} s")
    return f"time from the trace's first frame [s] (at {when})"


def plot_series(series, network: Network, title: str, out: Path,
                groups: Sequence[Sequence[tuple[str, str]]] | None = None, start_s: float = 0.0) -> None:
    """One panel per group of ``(message, signal)`` (default: one per signal), all in ``series``
    (times from ``start_s``, :func:`collect`)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [list(g) for g in groups] if groups else [[key] for key in series]
    unit, names = units(network), value_names(network)
    fig, axes = plt.subplots(len(groups), 1, sharex=True, figsize=(10, 2.2 * len(groups) + 0.8), squeeze=False)
    for ax, group in zip(axes[:, 0], groups):
        for m, s in group:
            t, v = series[m, s]
            ax.plot(t, v, lw=0.8, label=f"{m}.{s}", drawstyle="steps-post" if (m, s) in names else "default")
        choices = {k: n for key in group for k, n in names.get(key, {}).items()}
        if choices:
            ax.set_yticks(sorted(choices), [choices[k] for k in sorted(choices)], fontsize=7)
        units_here = sorted({unit.get(key) or "-" for key in group})
        label = group[0][1] if len(group) == 1 else " / ".join(s for _, s in group)
        ax.set_ylabel(f"{label}\n[{', '.join(units_here)}]", fontsize=8)
        if len(group) > 1:
            ax.legend(fontsize=7, loc="upper right")
        else:
            ax.set_title(f"{group[0][0]}.{group[0][1]}", fontsize=8, loc="left")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(time_label(start_s))
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
