"""Performance from the component models (docs/models.md §10): the 0–60 mph launch run on the bench, and
the steady-state top speed and gradeability from a vehicle's wheel-force functions."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ecus.plant.driveline import output_torque_nm
from ecus.plant.engine import EngineParams, wot_torque_nm
from ecus.plant.gearbox import GearboxParams, overall_ratio
from ecus.plant.glider import GliderParams, resistance_force_n
from ecus.plant.motor import MotorParams, torque_limits_for_dc_nm
from ecus.plant.reducer import ReducerParams, wheel_torque_nm
from ecus.units import J_PER_WH, KPH_PER_M_PER_S, M_PER_S_PER_MPH, mph_to_m_per_s
from ecus.vehicles.metrics import time_to_speed_s

ForceAvailable = Callable[[float], float]  # speed (m/s) → largest steady wheel force (N), best gear
RunCycle = Callable[[Any], Any]            # a Cycle → its RunResult (``bench.run``, or from a chosen SOC)

ACCEL_TARGET_M_PER_S = 100.0 * M_PER_S_PER_MPH  # far above 60 mph: the PID driver holds full pedal
ACCEL_DURATION_S = 30.0                          # launch run length (s); a geared car passes its own
GRADE_HOLD_S = 20.0 * 60.0                       # gradeability: 20 minutes on the grade (docs/models.md §10)
TEST_SPEED_M_PER_S = mph_to_m_per_s(60.0)        # 0–60 mph, and the gradeability speed


def hold_power_w(energy_wh: float) -> float:
    """Mean power (W) that spends ``energy_wh`` (Wh) over the ``GRADE_HOLD_S`` grade hold."""
    return energy_wh * J_PER_WH / GRADE_HOLD_S


def machine_wheel_force_n(motor: MotorParams, reducer: ReducerParams, wheel_radius_m: float, speed_m_per_s: float,
                          dc_budget_w: float, mech_w: float = float("inf")) -> float:
    """Steady wheel force (N) of a machine through a single-speed reducer at ``speed_m_per_s`` (m/s):
    its propel envelope within ``dc_budget_w`` (W) of DC power, at most ``mech_w`` (W) on the shaft
    (no cap at standstill), less the reducer's drag."""
    ratio = reducer.ratio
    omega = speed_m_per_s / wheel_radius_m * ratio
    t_dc = torque_limits_for_dc_nm(motor, omega, dc_budget_w, 0.0)[0]
    torque = min(t_dc, mech_w / omega) if omega > 0.0 else t_dc
    return wheel_torque_nm(torque, reducer.drag_nm(motor.torque_max_nm), ratio) / wheel_radius_m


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


def performance(bench, g: GliderParams, force_available: ForceAvailable, force_continuous: ForceAvailable | None = None,
                duration_s: float = ACCEL_DURATION_S, run: RunCycle | None = None) -> dict[str, float | None]:
    """The performance section: 0–60 mph (s) of a full-pedal launch of ``duration_s`` (s) run by ``run``
    (default ``bench.run``), top speed (km/h) on ``force_available``, and the gradeability (%) at
    60 mph on ``force_continuous`` (default ``force_available``)."""
    launch = bench.make_cycle("acceleration", [0.0, duration_s], [ACCEL_TARGET_M_PER_S] * 2)
    result = (run or bench.run)(launch)
    return {"zero_to_60_s": time_to_speed_s(result.history, TEST_SPEED_M_PER_S),
            "top_speed_kph": KPH_PER_M_PER_S * top_speed_m_per_s(g, force_available),
            "gradeability_pct": gradeability_pct(g, force_continuous or force_available, TEST_SPEED_M_PER_S)}
