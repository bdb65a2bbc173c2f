"""The choices of a through-the-road parallel hybrid in each interval of a cycle, for ``dp.solve``.

Backward-facing: the car follows the cycle exactly (``glider.interval_power``, one interval per
cycle sample step), so each interval asks a known wheel torque. The same component models as the
bench (docs/models.md §3-§6) price each way of meeting it:

- engine off: the rear machine alone (through its reducer, with the reducer's drag), within its
  torque envelope and the battery's power window less the 600 W DC/DC load;
- engine on at one of ``n_torques`` torques from its floor (``parallel.engine_min_power_kw``,
  10 kW) to WOT, in the cycle schedule's gear or the kick-down gear, the launch device slipping
  below its lock-up speed as on the bench; the machine makes up the rest either way (assist or
  charge), within its limits; or at the torque at which the engine alone meets the demand, the
  machine disabled (no standby loss, no reducer drag). An engine surplus the machine cannot absorb is not a choice (the
  bench never brakes the engine away);
- braking: the machine regenerates the vehicle's regen share of the brake demand (85 %, fading
  below ``regen_full_kph``) plus whatever a running engine pushes, within its limits; the friction
  brakes take the rest; or the friction brakes take it all (as at the top of the SOC window).

The accessory load is on the battery in every interval. Engine starts cost nothing (§11). The
strategy's own rules (modes, SOC band, threshold, the 5 s braking rule) are not imposed: the result
is the least fuel of any strategy within the components' limits and the 10 kW floor.

Two narrower bounds answer what a family of strategies could reach at best: ``line_only``, the engine
off or on its minimum-BSFC line (at least its floor, at most WOT) and nothing else (the plug-in's
"either operate completely along the BSFC line, or be turned off", 9.3.1, whatever its SOC rule and
timer); ``any_gear``, the engine in any gear that keeps it under redline instead of the schedule's
and the kick-down gear (whatever gear rule an HVSC might impose on the TCM).
"""

from __future__ import annotations

import numpy as np

from ecus.fuel_bound import machine as fbm
from ecus.fuel_bound.dp import Options
from ecus.hvsc.electric import regen_share
from ecus.hvsc.parallel_modes import launch_speed_rad_per_s, min_bsfc_line
from ecus.plant import engine as eng
from ecus.plant.gearbox import overall_ratio, schedule_for, select_gear, wheel_torque_nm
from ecus.units import KPH_PER_M_PER_S
from ecus.vehicles.params import VehicleParams


def _dsoc(p: VehicleParams, mc: fbm.Machine, machine_nm: float, dt_s: float) -> float:
    return fbm.dsoc(p, fbm.dc_power_w(p, mc, machine_nm) + p.accessory_w, dt_s)


def _gears(p: VehicleParams, schedule: str, speed_m_per_s: float, any_gear: bool) -> list[int]:
    e, g, r = p.engine, p.gearbox, p.glider.wheel_radius_m
    if any_gear:  # every gear (those past redline are left out by the caller)
        return list(range(1, len(g.ratios) + 1))
    return sorted({select_gear(g, s, speed_m_per_s, r, e.redline_rad_per_s) for s in (schedule, "acceleration")})


def _engine_alone_nm(g, gear: int, need_nm: float, lo: float, hi: float, w_e: float, w_in: float) -> float | None:
    """The engine torque in ``[lo, hi]`` whose wheel torque is ``need_nm`` (the machine idle, disabled:
    no standby loss, no reducer drag), by bisection; None if the demand is outside that range."""
    def at(torque_nm: float) -> float:  # rises with the torque
        return wheel_torque_nm(g, gear, torque_nm, w_e, w_in)

    if not at(lo) <= need_nm <= at(hi):
        return None
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if at(mid) < need_nm else (lo, mid)
    return 0.5 * (lo + hi)


def _engine_points(p: VehicleParams, schedule: str, speed_m_per_s: float, launch_rad_per_s: float,
                   n_torques: int, line=None, any_gear: bool = False, need_nm: float | None = None
                   ) -> list[tuple[float, float, float]]:
    """``(torque, speed, wheel torque)`` of the engine's choices, floor to WOT (or, with ``line``, a
    ``BsfcLine``: its torque only, within floor and WOT), in the cycle schedule's gear and in the
    kick-down gear (the acceleration schedule, the TCM's at full pedal), or in any gear. With
    ``need_nm`` (a propelling demand at the wheels) also the torque at which the engine alone meets it,
    as the bench's HVSCs ask where the engine covers the demand (mode 3, ECMS): on a grid of torques
    the machine would always make up a small rest and pay its constant loss and the reducer's drag."""
    e, g, r = p.engine, p.gearbox, p.glider.wheel_radius_m
    floor_w = 1000.0 * p.parallel.engine_min_power_kw
    if speed_m_per_s <= 0.0:
        return []
    points = []
    for gear in _gears(p, schedule, speed_m_per_s, any_gear):
        w_in = speed_m_per_s / r * overall_ratio(g, gear)
        if any_gear and w_in > e.redline_rad_per_s:
            continue
        w_e = max(w_in, launch_rad_per_s)
        wot = eng.wot_torque_nm(e, w_e)
        if wot * w_e >= floor_w:
            torques = (list(np.linspace(floor_w / w_e, wot, n_torques)) if line is None
                       else [min(max(line.torque_at(w_e), floor_w / w_e), wot)])
            if line is None and need_nm is not None and need_nm > 0.0:
                alone = _engine_alone_nm(g, gear, need_nm, floor_w / w_e, wot, w_e, w_in)
                torques += [] if alone is None else [alone]
            points += [(float(t), w_e, wheel_torque_nm(g, gear, float(t), w_e, w_in)) for t in torques]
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
            rest = need_nm - front  # none: the engine alone (the machine disabled)
            machine = fbm.torque_for_wheel_nm(mc, rest) if abs(rest) > 1e-6 * max(need_nm, 1.0) else 0.0
            if not -mc.regen_nm <= machine <= mc.propel_nm:
                continue
        fuel = eng.fuel_power_w(p.engine, torque, w_e, False) * dt_s if torque > 0.0 else 0.0
        out.append((fuel, _dsoc(p, mc, machine, dt_s), torque * w_e * dt_s))
    return out


def interval_options(p: VehicleParams, schedule: str, speed_m_per_s: float, force_n: float, dt_s: float,
                     launch_rad_per_s: float, n_torques: int, line=None, any_gear: bool = False
                     ) -> tuple[Options, bool]:
    """The interval's choices, and whether the demand could be met (if not, the one choice of the most
    wheel torque: WOT with the machine's full torque)."""
    mc = fbm.at_speed(p, speed_m_per_s)
    need = force_n * p.glider.wheel_radius_m
    engine = _engine_points(p, schedule, speed_m_per_s, launch_rad_per_s, n_torques, line, any_gear, need)
    choices = _choices(p, mc, speed_m_per_s, need, dt_s, engine)
    if choices:
        return Options(*(np.array(x) for x in zip(*choices))), True
    torque, w_e, _ = max(engine, key=lambda pt: pt[2], default=(0.0, 0.0, 0.0))
    fuel = eng.fuel_power_w(p.engine, torque, w_e, False) * dt_s if torque > 0.0 else 0.0
    choice = (fuel, _dsoc(p, mc, mc.propel_nm, dt_s), torque * w_e * dt_s)
    return Options(*(np.array([x]) for x in choice)), False


def cycle_options(p: VehicleParams, cycle_name: str, dt_s, speed_m_per_s, force_n,
                  n_torques: int = 30, line_only: bool = False, any_gear: bool = False
                  ) -> tuple[list[Options], int]:
    """Every interval's choices, and how many intervals asked more than the powertrain can give."""
    line = min_bsfc_line(p.engine) if line_only else None
    launch = launch_speed_rad_per_s(p.engine, 1000.0 * p.parallel.engine_min_power_kw)
    schedule = schedule_for(cycle_name)
    steps, short = [], 0
    for dt, v, f in zip(dt_s, speed_m_per_s, force_n):
        options, met = interval_options(p, schedule, float(v), float(f), float(dt), launch, n_torques, line,
                                        any_gear)
        steps.append(options)
        short += not met
    return steps, short
