"""The BENCH node: the test automation's own ECU (run control frames)."""

from __future__ import annotations

from collections.abc import Mapping

CYCLE_IDS = {"udds": 1, "hwfet": 2, "us06": 3}
RUN = 1


class BenchEcu:
    """Sends ``BENCH_Control`` (run state, cycle, elapsed time) every 100 ms."""

    node = "BENCH"
    period_s = 0.1
    tx = {"BENCH_Control": ("RunState", "CycleId", "ElapsedTime")}
    rx: Mapping[str, tuple[str, ...]] = {}

    def __init__(self, cycle_name: str) -> None:
        self._out = {"BENCH_Control": {"RunState": RUN, "CycleId": CYCLE_IDS.get(cycle_name, 0),
                                       "ElapsedTime": 0.0}}

    def step(self, t_s: float, rx) -> dict:
        self._out["BENCH_Control"]["ElapsedTime"] = t_s
        return self._out
