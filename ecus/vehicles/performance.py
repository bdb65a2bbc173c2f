"""Steady-state performance from the component models (MODELS.md §10): top speed and gradeability."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ecus.plant.driveline import output_torque_nm
from ecus.plant.engine import EngineParams, wot_torque_nm
from ecus.plant.gearbox import GearboxParams, overall_ratio
from ecus.plant.glider import GliderParams, resistance_force_n

ForceAvailable = Callable[[float], float]  # speed (m/s) → largest steady wheel force (N), best gear


def engine_wot_wheel_force_n(e: EngineParams, gearbox: GearboxParams, wheel_radius_m: float, speed_m_per_s: float,
                             accessory_w: float) -> float:
    """Largest steady wheel force (N) of the engine at WOT at ``speed_m_per_s`` (m/s), over the gears that keep
    it under redline (the engine at least at idle), after the driveline loss. ``accessory_w`` (W) is a
    mechanical load on the shaft, taken off the WOT torque (0 where the accessories are electric)."""
    best = 0.0
    for gear in range(1, len(gearbox.ratios) + 1):
        ratio = overall_ratio(gearbox, gear)
        omega = max(speed_m_per_s / wheel_radius_m * ratio, e.idle_rad_per_s)
        if omega > e.redline_rad_per_s:
            continue
        t_in = wot_torque_nm(e, omega) - accessory_w / omega
        best = max(best, output_torque_nm(gearbox.driveline, t_in, omega, ratio) / wheel_radius_m)
    return best


def top_speed_m_per_s(g: GliderParams, force_available: ForceAvailable, v_max_m_per_s: float = 120.0,
                      step_m_per_s: float = 0.05) -> float:
    """Highest speed on the flat at test mass where the drive can hold the road load."""
    best = 0.0
    for v in np.arange(step_m_per_s, v_max_m_per_s, step_m_per_s):
        if force_available(float(v)) >= float(resistance_force_n(g, float(v))):
            best = float(v)
    return best


def gradeability_pct(g: GliderParams, force_available: ForceAvailable, speed_m_per_s: float) -> float:
    """Steepest grade (%) held at ``speed_m_per_s`` at GVWR with the continuous drive force."""
    force = force_available(speed_m_per_s)
    lo, hi = 0.0, 1.0
    if force < float(resistance_force_n(g, speed_m_per_s, 0.0, g.gvwr_kg)):
        return 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if force >= float(resistance_force_n(g, speed_m_per_s, mid, g.gvwr_kg)):
            lo = mid
        else:
            hi = mid
    return 100.0 * lo
