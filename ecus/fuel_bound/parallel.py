"""The choices of a through-the-road parallel hybrid in each interval of a cycle, for ``dp.solve``.

Backward-facing: the car follows the cycle exactly (``glider.interval_power``, one interval per
cycle sample step), so each interval asks a known wheel torque. The same component models as the
bench (MODELS.md §3-§6) price each way of meeting it:

- engine off: the rear machine alone (through its reducer, with the reducer's drag), within its
  torque envelope and the battery's power window less the 600 W DC/DC load;
- engine on at one of ``n_torques`` torques from its floor (``parallel.engine_min_power_kw``,
  10 kW) to WOT, in the cycle schedule's gear or the kick-down gear, the launch device slipping
  below its lock-up speed as on the bench; the machine makes up the rest either way (assist or
  charge), within its limits. An engine surplus the machine cannot absorb is not a choice (the
  bench never brakes the engine away);
- braking: the machine regenerates the vehicle's regen share of the brake demand (85 %, fading
  below ``regen_full_kph``) plus whatever a running engine pushes, within its limits; the friction
  brakes take the rest; or the friction brakes take it all (as at the top of the SOC window).

The accessory load is on the battery in every interval. Engine starts cost nothing (§11). The
strategy's own rules (modes, SOC band, threshold, the 5 s braking rule) are not imposed: the result
is the least fuel of any strategy within the components' limits and the 10 kW floor.
"""

from __future__ import annotations

import numpy as np

from ecus.fuel_bound import machine as fbm
from ecus.fuel_bound.dp import Options
from ecus.hvsc.electric import regen_share
from ecus.hvsc.parallel_modes import launch_speed_rad_per_s
from ecus.plant import engine as eng
from ecus.plant.gearbox import overall_ratio, schedule_for, select_gear, wheel_torque_nm
from ecus.units import KPH_PER_M_PER_S
from ecus.vehicles.params import VehicleParams


def _dsoc(p: VehicleParams, mc: fbm.Machine, machine_nm: float, dt_s: float) -> float:
    return fbm.dsoc(p, fbm.dc_power_w(p, mc, machine_nm) + p.accessory_w, dt_s)


def _engine_points(p: VehicleParams, schedule: str, speed_m_per_s: float, launch_rad_per_s: float,
                   n_torques: int) -> list[tuple[float, float, float]]:
    """``(torque, speed, wheel torque)`` of the engine's choices, floor to WOT, in the cycle schedule's
    gear and in the kick-down gear (the acceleration schedule, the TCM's at full pedal)."""
    e, g, r = p.engine, p.gearbox, p.glider.wheel_radius_m
    floor_w = 1000.0 * p.parallel.engine_min_power_kw
    if speed_m_per_s <= 0.0:
        return []
    points = []
    for gear in sorted({select_gear(g, s, speed_m_per_s, r, e.redline_rad_per_s) for s in (schedule, "acceleration")}):
        w_in = speed_m_per_s / r * overall_ratio(g, gear)
        w_e = max(w_in, launch_rad_per_s)
        wot = eng.wot_torque_nm(e, w_e)
        if wot * w_e >= floor_w:
            points += [(float(t), w_e, wheel_torque_nm(g, gear, float(t), w_e, w_in))
                       for t in np.linspace(floor_w / w_e, wot, n_torques)]
    return points


def _choices(p: VehicleParams, mc: fbm.Machine, speed_m_per_s: float, need_nm: float, dt_s: float,
             engine: list[tuple[float, float, float]]) -> list[tuple[float, float, float]]:
    """``(fuel J, dsoc, shaft J)`` of each way (engine off, or at one of its points) that meets
    ``need_nm`` at the wheels."""
    out = []
    if need_nm < 0.0:  # the friction brakes alone (the battery full, or regen not worth it)
        out.append((0.0, _dsoc(p, mc, 0.0, dt_s), 0.0))
    for torque, w_e, front in [(0.0, 0.0, 0.0), *engine]:
        if need_nm < 0.0:  # braking: regen share of the demand plus the engine's push, friction the rest
            want = regen_share(p.hvsc, speed_m_per_s * KPH_PER_M_PER_S) * -need_nm + front
            machine = fbm.regen_nm(mc, want)
        else:
            machine = fbm.torque_for_wheel_nm(mc, need_nm - front)
            if not -mc.regen_nm <= machine <= mc.propel_nm:
                continue
        fuel = eng.fuel_power_w(p.engine, torque, w_e, False) * dt_s if torque > 0.0 else 0.0
        out.append((fuel, _dsoc(p, mc, machine, dt_s), torque * w_e * dt_s))
    return out


def interval_options(p: VehicleParams, schedule: str, speed_m_per_s: float, force_n: float, dt_s: float,
                     launch_rad_per_s: float, n_torques: int) -> tuple[Options, bool]:
    """The interval's choices, and whether the demand could be met (if not, the one choice of the most
    wheel torque: WOT with the machine's full torque)."""
    mc = fbm.at_speed(p, speed_m_per_s)
    need = force_n * p.glider.wheel_radius_m
    engine = _engine_points(p, schedule, speed_m_per_s, launch_rad_per_s, n_torques)
    choices = _choices(p, mc, speed_m_per_s, need, dt_s, engine)
    if choices:
        return Options(*(np.array(x) for x in zip(*choices))), True
    torque, w_e, _ = max(engine, key=lambda pt: pt[2], default=(0.0, 0.0, 0.0))
    fuel = eng.fuel_power_w(p.engine, torque, w_e, False) * dt_s if torque > 0.0 else 0.0
    choice = (fuel, _dsoc(p, mc, mc.propel_nm, dt_s), torque * w_e * dt_s)
    return Options(*(np.array([x]) for x in choice)), False


def cycle_options(p: VehicleParams, cycle_name: str, dt_s, speed_m_per_s, force_n,
                  n_torques: int = 30) -> tuple[list[Options], int]:
    """Every interval's choices, and how many intervals asked more than the powertrain can give."""
    launch = launch_speed_rad_per_s(p.engine, 1000.0 * p.parallel.engine_min_power_kw)
    schedule = schedule_for(cycle_name)
    steps, short = [], 0
    for dt, v, f in zip(dt_s, speed_m_per_s, force_n):
        options, met = interval_options(p, schedule, float(v), float(f), float(dt), launch, n_torques)
        steps.append(options)
        short += not met
    return steps, short
