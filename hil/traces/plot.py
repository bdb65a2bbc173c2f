"""Signals of a trace over time, a PNG (matplotlib, imported on use): one panel per group of
signals (``A+B,C``: A and B overlaid, C below). Time runs from the trace's first frame (s), so a
real-time trace's epoch stamps do not push the axis to 1.8e9 s. A signal with a DBC value table or
an integer scaling is drawn as steps (held to the next frame), a value table's names as tick labels;
a signal seen once is a marker."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from datetime import datetime, timezone
from pathlib import Path

import can

from hil.errors import HilError
from hil.network import Network, SignalInfo
from hil.traces.decode import FrameDecoder, units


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


def is_stepped(info: SignalInfo) -> bool:
    """Whether a signal takes whole values only: a value table, or an integer scale and offset."""
    return bool(info.choices) or (float(info.scale).is_integer() and float(info.offset).is_integer())


def shown_names(info: SignalInfo, values: Sequence[float]) -> dict[float, str]:
    """``{physical value: name}`` for the y ticks: the value table's run of consecutive raw values from
    its lowest, and any other named value the signal takes (a ``15: Invalid`` that never occurs does
    not stretch the panel)."""
    raws = sorted(info.choices)
    run = {r for i, r in enumerate(raws) if r - raws[0] == i}
    taken = {round((v - info.offset) / info.scale) for v in values}
    return {r * info.scale + info.offset: n for r, n in info.choices.items() if r in run or r in taken}


def overlay_names(tables: Sequence[dict[float, str]]) -> dict[float, str]:
    """The y tick names of a panel of several signals: each value's names in panel order, ``a / b``
    where two value tables name it differently (an overlay of EngineState and HvscState)."""
    names: dict[float, list[str]] = {}
    for table in tables:
        for value, name in table.items():
            if name not in names.setdefault(value, []):
                names[value].append(name)
    return {value: " / ".join(n) for value, n in names.items()}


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
    from matplotlib.ticker import MaxNLocator

    groups = [list(g) for g in groups] if groups else [[key] for key in series]
    unit = units(network)
    info = {(m.name, s.name): s for m in network.messages for s in m.signal_info.values()}
    fig, axes = plt.subplots(len(groups), 1, sharex=True, figsize=(10, 2.2 * len(groups) + 0.8), squeeze=False)
    for ax, group in zip(axes[:, 0], groups):
        for m, s in group:
            t, v = series[m, s]
            ax.plot(t, v, lw=0.8, label=f"{m}.{s}", drawstyle="steps-post" if is_stepped(info[m, s]) else "default",
                    marker="o" if len(t) == 1 else None, ms=4)
        choices = overlay_names([shown_names(info[key], series[key][1]) for key in group])
        if choices:
            ax.set_yticks(sorted(choices), [choices[k] for k in sorted(choices)], fontsize=7)
        elif all(is_stepped(info[key]) for key in group):
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
            lo, hi = min(min(series[key][1]) for key in group), max(max(series[key][1]) for key in group)
            if hi - lo < 2:  # a flat integer: whole-number ticks around it, not ±0.05
                ax.set_ylim(lo - 1, hi + 1)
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
