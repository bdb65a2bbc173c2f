"""The choices of a series hybrid in each interval of a cycle, for ``dp.solve``.

Backward-facing, as ``parallel``: the traction machine meets the wheel torque through its reducer
(regenerating the vehicle's regen share of a brake demand, or leaving it all to the friction brakes);
the genset is off, or on its best-efficiency operating line (``ecus.plant.genset.operating_line``,
the GCU's own) at one of the line's electrical powers from its minimum (``hvsc.genset.min_power_kw``,
10 kW) to its rating. The battery takes the difference with the 600 W DC/DC load, within its peak
power. Minimum on/off times and the strategy's SOC band are not imposed.
"""

from __future__ import annotations

import numpy as np

from ecus.fuel_bound import machine as fbm
from ecus.fuel_bound.dp import Options
from ecus.hvsc.electric import regen_share
from ecus.plant import battery as bat
from ecus.plant.genset import operating_line
from ecus.units import KPH_PER_M_PER_S


def genset_points(p) -> list[tuple[float, float, float]]:
    """``(electrical power, fuel power, shaft power)`` (W): off, and the operating line from the
    minimum power up."""
    line = operating_line(p.engine, p.generator)
    floor_w = 1000.0 * p.hvsc.genset.min_power_kw
    return [(0.0, 0.0, 0.0), *((pw, fw, t * w) for pw, fw, t, w in
                               zip(line.power_w, line.fuel_w, line.torque_nm, line.speed_rad_per_s) if pw >= floor_w)]


def interval_options(p, speed_m_per_s: float, force_n: float, dt_s: float,
                     gensets: list[tuple[float, float, float]]) -> tuple[Options, bool]:
    """The interval's choices, and whether the machine could meet the demand (if not: its full torque)."""
    mc = fbm.at_speed(p, speed_m_per_s)
    need = force_n * p.glider.wheel_radius_m
    if need < 0.0:
        share = regen_share(p.hvsc, speed_m_per_s * KPH_PER_M_PER_S)
        machines, met = [fbm.regen_nm(mc, share * -need), 0.0], True
    else:
        wanted = fbm.torque_for_wheel_nm(mc, need)
        met = wanted <= mc.propel_nm
        machines = [min(wanted, mc.propel_nm)]
    discharge, charge = bat.power_limits_w(p.battery, 0.5 * (p.battery.soc_min + p.battery.soc_max))
    choices = []
    for machine in machines:
        load_w = fbm.dc_power_w(p, mc, machine) + p.accessory_w
        for electric_w, fuel_w, shaft_w in gensets:
            terminal = load_w - electric_w
            if -charge <= terminal <= discharge:
                choices.append((fuel_w * dt_s, fbm.dsoc(p, terminal, dt_s), shaft_w * dt_s))
    if not choices:  # nothing fits the battery's window: the genset's most, whatever the battery does
        electric_w, fuel_w, shaft_w = gensets[-1]
        choices, met = [(fuel_w * dt_s, fbm.dsoc(p, load_w - electric_w, dt_s), shaft_w * dt_s)], False
    return Options(*(np.array(x) for x in zip(*choices))), met


def cycle_options(p, cycle_name: str, dt_s, speed_m_per_s, force_n) -> tuple[list[Options], int]:
    """Every interval's choices, and how many intervals asked more than the powertrain can give."""
    gensets = genset_points(p)
    steps, short = [], 0
    for dt, v, f in zip(dt_s, speed_m_per_s, force_n):
        options, met = interval_options(p, float(v), float(f), float(dt), gensets)
        steps.append(options)
        short += not met
    return steps, short
