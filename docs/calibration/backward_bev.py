"""Backward check of the battery-electric car: the published equations alone, no bench, no driver.

Usage: python docs/calibration/backward_bev.py   (a few seconds)

Each cycle is followed exactly (10 ms steps, linear between the 1 Hz
samples) at the bev's test mass. Motor-side torque = wheel torque + the
reducer's constant drag; braking: the motor takes ``regen_fraction`` of the
wheel braking (less the drag), no low-speed cut-off; motor loss map, DC/DC
load and internal-resistance battery exactly as in ecus/plant. The result
(battery internal energy per km) is what the equations give before any
bench effect: compare it with the study (targets.yaml) and with the forward
runs (docs/validation.md). It is within 2 % of the study on every cycle,
so the motor and battery need no calibration (docs/calibration.md).
"""

from __future__ import annotations

import numpy as np

from ecus.plant import battery as bat
from ecus.plant import motor as mot
from ecus.plant.glider import interval_power
from ecus.units import J_PER_WH
from ecus.vehicles import catalog
from hil.cycles import load_cycle
from hil.study.validation import load_targets

CYCLES = ("udds", "hwfet", "us06")


def battery_dc_wh_per_km(cycle_name: str, dt_s: float = 0.01) -> tuple[float, float]:
    p = catalog.params("bev")
    c = load_cycle(cycle_name)
    t = np.arange(0.0, c.time_s[-1] + dt_s / 2, dt_s)
    v = np.interp(t, c.time_s, c.speed_m_per_s)
    dt, v_mean, force, power = interval_power(p.glider, t, v, np.interp(t, c.time_s, c.grade))
    r, ratio = p.glider.wheel_radius_m, p.reducer.ratio
    omega = v_mean / r * ratio
    wheel_nm = force * r / ratio                      # motor-referred wheel torque
    drag = p.reducer.loss_torque_fraction * p.motor.torque_max_nm
    motor_nm = np.where(wheel_nm > 0.0, wheel_nm + drag,
                        np.where(wheel_nm < 0.0, np.minimum(p.hvsc.regen_fraction * wheel_nm + drag, 0.0), 0.0))
    dc_w = mot.dc_power_w(p.motor, motor_nm, omega) + p.accessory_w
    current = bat.current_a(p.battery.voc_v, bat.r_int_ohm(p.battery), dc_w)
    km = float(np.sum(v_mean * dt)) / 1000.0
    internal_wh = float(np.sum(p.battery.voc_v * current * dt)) / J_PER_WH
    return internal_wh / km, float(np.sum(power * dt)) / J_PER_WH / km


def main() -> None:
    ref = load_targets()["bev"]
    print(f"{'cycle':<6} {'net tractive':>13} {'battery DC':>11} {'study':>7} {'error':>8}")
    for name in CYCLES:
        dc, net = battery_dc_wh_per_km(name)
        study = ref[name]["battery_dc_wh_per_km"]
        print(f"{name:<6} {net:>13.1f} {dc:>11.1f} {study:>7.1f} {100 * (dc - study) / study:>+7.2f} %")


if __name__ == "__main__":
    main()
