"""The traction machine's side of an interval, for the fuel bound's choices: the machine through its
single-speed reducer (drag against the power flow), its envelope and DC window, and the battery
(the 600 W DC/DC load on it in every interval; a genset's DC power beside it for the series car)."""

from __future__ import annotations

from dataclasses import dataclass

from ecus.plant import battery as bat
from ecus.plant import motor as mot
from ecus.plant import reducer


@dataclass(frozen=True)
class Machine:
    """The machine in one interval: speed, torque limits, the reducer."""

    speed_rad_per_s: float
    propel_nm: float          # torque magnitudes allowed by the envelope and the battery's DC window
    regen_nm: float
    drag_nm: float            # the reducer's drag at the machine
    ratio: float


def at_speed(p, speed_m_per_s: float) -> Machine:
    """The machine at a vehicle speed, its limits within the battery's peak power less (plus) the
    accessory load (the window's middle: no SOC edge)."""
    b, m, red = p.battery, p.motor, p.reducer
    omega = speed_m_per_s / p.glider.wheel_radius_m * red.ratio
    discharge, charge = bat.power_limits_w(b, 0.5 * (b.soc_min + b.soc_max))
    propel, regen = mot.torque_limits_for_dc_nm(m, omega, discharge - p.accessory_w, charge + p.accessory_w)
    return Machine(omega, propel, regen, red.drag_nm(m.torque_max_nm), red.ratio)


def torque_for_wheel_nm(mc: Machine, wheel_nm: float) -> float:
    """Machine torque giving ``wheel_nm`` at the wheels; 0 where the reducer's drag cannot be overcome
    (a braking torque smaller than the drag is left to the road or the friction brakes)."""
    return reducer.machine_torque_nm(wheel_nm, mc.drag_nm, mc.ratio)


def regen_nm(mc: Machine, absorb_wheel_nm: float) -> float:
    """Machine torque (<= 0) absorbing up to ``absorb_wheel_nm`` (>= 0) at the wheels, within its limit."""
    return max(torque_for_wheel_nm(mc, -absorb_wheel_nm), -mc.regen_nm) if absorb_wheel_nm > 0.0 else 0.0


def dc_power_w(p, mc: Machine, machine_nm: float) -> float:
    """The machine's DC power (W), 0 when disabled (no torque: no standby loss)."""
    return float(mot.dc_power_w(p.motor, machine_nm, mc.speed_rad_per_s)) if machine_nm != 0.0 else 0.0


def dsoc(p, terminal_w: float, dt_s: float) -> float:
    """SOC change over an interval with the battery's terminals at ``terminal_w`` (+ = discharge)."""
    b = p.battery
    current = float(bat.current_a(b.voc_v, bat.r_int_ohm(b), terminal_w))
    return -b.voc_v * current * dt_s / (bat.energy_wh(b) * 3600.0)
