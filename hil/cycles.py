"""Drive cycles: CSV files ``time_s,speed_mps[,grade]`` (UTF-8, with or without a byte-order mark),
validated on load."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hil.errors import CycleError, HilError
from hil.paths import CYCLES_DIR
from hil.runtime.schedule import to_ns

REQUIRED = ("time_s", "speed_mps")
#: plausibility limits of a road vehicle's trace: faster (324 km/h) or harsher (about 1 g) is a
#: unit mistake (km/h or mph in the speed_mps column) or a corrupt file
MAX_SPEED_M_PER_S = 90.0
MAX_ACCEL_M_PER_S2 = 10.0


@dataclass(frozen=True)
class Cycle:
    """A speed trace: time (s), speed (m/s) and grade (fraction) per sample."""

    name: str
    time_s: np.ndarray
    speed_m_per_s: np.ndarray
    grade: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])


def cycle_names(directory: Path = CYCLES_DIR) -> list[str]:
    """The cycles shipped in ``cycles/``."""
    return sorted(p.stem for p in directory.glob("*.csv"))


def resolve_cycle(name_or_path: str, directory: Path = CYCLES_DIR) -> Path:
    """A shipped cycle by name, or a CSV path."""
    if name_or_path.endswith(".csv") or "/" in name_or_path:
        path = Path(name_or_path)
        if not path.is_file():
            raise CycleError(f"{path}: cycle file not found")
        return path
    path = directory / f"{name_or_path}.csv"
    if not path.is_file():
        raise CycleError(f"unknown cycle {name_or_path!r}: expected one of {', '.join(cycle_names(directory))} "
                         f"or a path to a .csv file")
    return path


def _parse_rows(path: Path) -> tuple[list[str], list[tuple[int, list[float]]]]:
    try:
        text = path.read_text(encoding="utf-8-sig")  # spreadsheets write a BOM
    except (OSError, UnicodeDecodeError) as exc:
        raise CycleError(f"{path}: cannot read cycle: {exc}") from None
    reader = csv.reader(line for line in text.splitlines() if line.strip())
    header = next(reader, None)
    if header is None:
        raise CycleError(f"{path}: empty cycle file (expected a header {','.join(REQUIRED)},grade)")
    header = [h.strip() for h in header]
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise CycleError(f"{path}: missing column(s) {', '.join(missing)} (header is {','.join(header)})")
    rows = []
    for lineno, row in enumerate(reader, start=2):
        if len(row) != len(header):
            raise CycleError(f"{path}, line {lineno}: {len(row)} fields, expected {len(header)}")
        try:
            values = [float(x) for x in row]
        except ValueError:
            raise CycleError(f"{path}, line {lineno}: non-numeric value in {','.join(row)!r}") from None
        for name, v in zip(header, values):
            if not math.isfinite(v):
                raise CycleError(f"{path}, line {lineno}: {name} {v:g} is not a finite number")
        rows.append((lineno, values))
    return header, rows


def load_cycle(name_or_path: str, directory: Path = CYCLES_DIR) -> Cycle:
    """Load and check a cycle: at least two samples, time >= 0 and strictly increasing, speed >= 0 and
    plausible (``MAX_SPEED_M_PER_S``, ``MAX_ACCEL_M_PER_S2``); every value finite."""
    path = resolve_cycle(name_or_path, directory)
    header, rows = _parse_rows(path)
    if len(rows) < 2:
        raise CycleError(f"{path}: a cycle needs at least two samples, found {len(rows)}")
    col = {name: header.index(name) for name in header}
    t_prev = -math.inf
    for lineno, values in rows:
        t, v = values[col["time_s"]], values[col["speed_mps"]]
        if t < 0:
            raise CycleError(f"{path}, line {lineno}: negative time_s {t:g} (a cycle's times count from 0)")
        if t <= t_prev:
            raise CycleError(f"{path}, line {lineno}: time_s {t:g} is not greater than the previous {t_prev:g}")
        if v < 0:
            raise CycleError(f"{path}, line {lineno}: negative speed_mps {v:g}")
        t_prev = t
    data = np.array([values for _, values in rows])
    grade = data[:, col["grade"]] if "grade" in col else np.zeros(len(rows))
    if np.any(np.abs(grade) > 1):
        raise CycleError(f"{path}: grade is a fraction; |grade| > 1 found")
    _check_plausible(path, data[:, col["time_s"]], data[:, col["speed_mps"]])
    name = path.stem if path.parent.resolve() == directory.resolve() else str(path)
    time_s = data[:, col["time_s"]]
    return Cycle(name, time_s - time_s[0], data[:, col["speed_mps"]], grade)


def _check_plausible(path: Path, time_s: np.ndarray, speed_m_per_s: np.ndarray) -> None:
    hint = "; is the speed_mps column in km/h or mph? (speed_mps is m/s: km/h ÷ 3.6, mph × 0.44704)"
    top = float(speed_m_per_s.max())
    if top > MAX_SPEED_M_PER_S:
        raise CycleError(f"{path}: speed_mps reaches {top:g} m/s ({top * 3.6:.0f} km/h), above the "
                         f"{MAX_SPEED_M_PER_S:g} m/s a road vehicle's cycle may ask{hint}")
    accel = np.abs(np.diff(speed_m_per_s) / np.diff(time_s))
    k = int(np.argmax(accel))
    if accel[k] > MAX_ACCEL_M_PER_S2:
        raise CycleError(f"{path}: {accel[k]:.3g} m/s² between t = {time_s[k]:g} and {time_s[k + 1]:g} s, "
                         f"harsher than the {MAX_ACCEL_M_PER_S2:g} m/s² (about 1 g) a cycle may ask{hint}")


def truncate(cycle: Cycle, duration_s: float) -> Cycle:
    """The first ``duration_s`` seconds of a cycle (same name: same shift schedule). A cut between two
    samples ends with one at ``duration_s``, on the line between them."""
    if duration_s >= cycle.time_s[-1]:
        return cycle
    keep = cycle.time_s < duration_s
    t = np.append(cycle.time_s[keep], duration_s)
    return Cycle(cycle.name, t, *(np.append(x[keep], np.interp(duration_s, cycle.time_s, x))
                                  for x in (cycle.speed_m_per_s, cycle.grade)))


def check_duration(duration_s: float | None, tick_ns: int) -> None:
    """``--duration``: None (the whole cycle) or a finite number of seconds (not nan, not inf), at least
    one ``tick_ns`` (the bench's step, ns: ``hil.ecu.common_tick_ns``)."""
    if duration_s is None:
        return
    if not 0.0 < duration_s < math.inf:
        raise HilError(f"--duration {duration_s:g}: expected a positive number of seconds")
    if to_ns(duration_s) < tick_ns:
        raise HilError(f"--duration {duration_s:g}: shorter than one tick ({tick_ns / 1e9:g} s): nothing would run")
