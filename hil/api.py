"""The bench from Python (a notebook, a script): ``hil.run`` and ``hil.table``, as ``hil run`` and
``hil table`` do them (docs/api.md).

    import hil
    r = hil.run("conv-100kw", cycle="udds", set={"engine.scale": 0.84}, faults=["drop:ECM_Status@300s+1s"])
    r.metrics["fuel_wh_per_km"]; r.history["VDS.speed_m_per_s"]; r.to_pandas()
    t = hil.table("glider")

Imported only when one of them is called (``hil.__getattr__``), so ``import hil`` stays cheap. Bad
input is the CLI's :class:`hil.errors.HilError`, with the same one-line messages.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from hil.cycles import check_duration, load_cycle, truncate
from hil.ecu import common_tick_ns
from hil.errors import HilError
from hil.faults import fault_specs
from hil.network import Network
from hil.overrides import parse_overrides
from hil.paths import DBC_DEFAULT
from hil.results import RunResult
from hil.runtime.runner import run_direct, run_lockstep, run_realtime
from hil.traces import check_log_path
from hil.vehicles import load_vehicle

MODES = ("lockstep", "direct", "realtime")


def _vehicle(name: str, set: Mapping[str, Any] | Sequence[str] | None):
    """The vehicle with ``set`` overrides: a mapping ``{"key.path": value}`` or ``--set`` strings."""
    if set is None:
        return load_vehicle(name, {})
    items = [f"{k}={v!r}" if not isinstance(v, str) else f"{k}={v}" for k, v in set.items()] \
        if isinstance(set, Mapping) else list(set)
    return load_vehicle(name, parse_overrides(items))


def run(vehicle: str, cycle: str = "udds", *, set: Mapping[str, Any] | Sequence[str] | None = None,
        faults: Sequence[str] = (), duration_s: float | None = None, mode: str = "lockstep",
        bus: str = "virtual", channel: str = "hil", logs: Sequence[str | Path] = (),
        dbc: str | Path = DBC_DEFAULT, progress: Callable[[float], None] | None = None) -> RunResult:
    """One run of ``vehicle`` on ``cycle`` (a name or a CSV path), as ``hil run`` does it.

    ``set``: overrides of the vehicle file; ``faults``: fault specs (docs/faults.md);
    ``duration_s``: stop after so many seconds of the cycle; ``mode``: ``lockstep`` (over CAN, the
    default), ``direct`` (no frames, ``--no-bus``) or ``realtime`` (paced by the wall clock over
    ``bus``/``channel``); ``logs``: trace files to write. The result's ``metrics``, ``history``
    (numpy columns), ``dut``, ``faults`` and ``to_json()`` are ``hil run --json``'s."""
    if mode not in MODES:
        raise HilError(f"mode {mode!r}: expected one of {', '.join(MODES)}")
    paths = [check_log_path(p) for p in logs]
    network, loaded, built = Network.from_file(dbc), load_cycle(str(cycle)), _vehicle(vehicle, set)
    check_duration(duration_s, common_tick_ns(network, built.build_ecus(loaded)))
    specs = fault_specs(list(faults), [], network)
    if mode == "realtime":
        return run_realtime(built, loaded, network, bus, channel, duration_s, paths, progress, faults=specs)
    if duration_s is not None:
        loaded = truncate(loaded, duration_s)
    if mode == "direct":
        if specs or paths:
            raise HilError("mode 'direct' sends no frames: it cannot write logs or inject faults")
        return run_direct(built, loaded, network, progress)
    return run_lockstep(built, loaded, network, paths, progress, faults=specs)


def table(vehicle: str, *, set: Mapping[str, Any] | Sequence[str] | None = None, bus: bool = True,
          dbc: str | Path = DBC_DEFAULT) -> dict[str, Any]:
    """The study's table for ``vehicle``, as ``hil table NAME --json`` prints it (``bus=False``: the
    direct path, ``--no-bus``)."""
    from hil.study.tables import vehicle_table
    return vehicle_table(_vehicle(vehicle, set), Network.from_file(dbc), bus=bus).table
