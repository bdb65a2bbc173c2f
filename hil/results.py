"""Run results: the columnar history of a run and the results contract."""

from __future__ import annotations

from array import array
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hil.errors import HilError


class History:
    """Columns ``"NODE.key"`` of ECU snapshots, appended every ``save_interval`` ticks. A column is an
    ``array('d')``: each value is stored as the double ``np.asarray(..., dtype=float)`` would make of it,
    without keeping a float object per sample."""

    def __init__(self, save_interval: int = 1) -> None:
        if save_interval < 1:
            raise ValueError("save_interval must be >= 1")
        self.save_interval = save_interval
        self._columns: dict[str, array[float]] = {"t_s": array("d")}
        self._by_node: dict[str, dict[str, array[float]]] = {}  # node → key → its column (no name built a tick)

    def record(self, t_s: float, snapshots: dict[str, dict[str, float]]) -> None:
        cols, by_node = self._columns, self._by_node
        cols["t_s"].append(t_s)
        for node, snap in snapshots.items():
            node_cols = by_node.get(node)
            if node_cols is None:
                node_cols = by_node[node] = {}
            for key, value in snap.items():
                col = node_cols.get(key)
                if col is None:
                    col = node_cols[key] = cols.setdefault(f"{node}.{key}", array("d"))
                col.append(value)

    def arrays(self) -> dict[str, np.ndarray]:
        """The columns as float arrays (copies), built once at the end."""
        return {k: np.array(v, dtype=float) for k, v in self._columns.items()}


@dataclass
class RunResult:
    """What ``hil run --json`` prints (docs/results.md)."""

    vehicle: str
    cycle: str
    mode: str
    metrics: dict[str, Any]
    trace_misses: int
    timing: dict[str, Any]
    history: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    faults: list[dict[str, Any]] | None = None  # runs with injected faults: hil.faults.observer
    #: what the reader must know about figures that are null or nodes that sent nothing
    notes: list[str] = field(default_factory=list)
    #: expected nodes none of whose frames reached the bench (real time, several processes)
    silent_nodes: list[str] = field(default_factory=list)
    #: the verdict on the device under test (runs over a bus): hil.dut
    dut: dict[str, Any] | None = None

    def to_pandas(self):
        """The history as a ``pandas.DataFrame`` indexed by ``t_s`` (pandas is an optional extra)."""
        try:
            import pandas as pd  # type: ignore[import-untyped]  # an optional extra, without stubs
        except ImportError:
            raise HilError("RunResult.to_pandas needs pandas: .venv/bin/pip install pandas") from None
        return pd.DataFrame(self.history).set_index("t_s")

    def to_json(self) -> dict[str, Any]:
        out = {"vehicle": self.vehicle, "cycle": self.cycle, "mode": self.mode,
               "metrics": self.metrics, "trace_misses": self.trace_misses, "timing": self.timing}
        if self.faults is not None:
            out["faults"] = self.faults
        if self.silent_nodes:
            out["silent_nodes"] = self.silent_nodes
        if self.dut is not None:
            out["dut"] = self.dut
        if self.notes:
            out["notes"] = self.notes
        return out
