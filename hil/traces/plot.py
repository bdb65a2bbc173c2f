"""Signals of a trace over time: one panel per signal, a PNG (matplotlib, imported on use)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import can

from hil.errors import HilError
from hil.network import Network
from hil.traces.decode import FrameDecoder, units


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


def collect(frames: Iterable[can.Message], network: Network, wanted: list[tuple[str, str]]):
    """``{(message, signal): (times, values)}`` and the decoder (its stats) for the wanted signals."""
    series = {w: ([], []) for w in wanted}
    by_msg: dict[str, list[str]] = {}
    for m, s in wanted:
        by_msg.setdefault(m, []).append(s)
    decoder = FrameDecoder(network)
    for msg in frames:
        d = decoder.decode(msg)
        if d is None or d.message not in by_msg:
            continue
        for s in by_msg[d.message]:
            if s in d.values:
                t, v = series[d.message, s]
                t.append(d.t_s)
                v.append(d.values[s])
    return series, decoder


def plot_series(series, network: Network, title: str, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    unit = units(network)
    fig, axes = plt.subplots(len(series), 1, sharex=True, figsize=(10, 2.2 * len(series) + 0.8), squeeze=False)
    for ax, ((m, s), (t, v)) in zip(axes[:, 0], series.items()):
        ax.plot(t, v, lw=0.8)
        ax.set_ylabel(f"{s}\n[{unit.get((m, s)) or '-'}]", fontsize=8)
        ax.set_title(f"{m}.{s}", fontsize=8, loc="left")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
