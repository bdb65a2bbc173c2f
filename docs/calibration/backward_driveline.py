"""Backward check of the driveline: its loss over each cycle under each reading, no bench, no driver.

Usage: python docs/calibration/backward_driveline.py   (a few seconds)

conv-100kw's glider follows each cycle exactly (10 ms steps, linear between
the 1 Hz samples); propulsion only (wheel force > 0); the gear from the
cycle's speed-window schedule; the gearbox input turning at wheel speed ×
ratio. The loss of the GM 6T30 (per km of the cycle) is priced three ways:
- torque-speed, output side (docs/models.md §4 rev., the bench's default): Eq. 3-17
  of the wheel torque and wheel rpm, loss ≥ 0;
- torque-speed, input side: Eq. 3-17 of the engine-side torque and rpm;
- power-loss (§2, the same 6T30 in the study's Table 3-4): P_loss(P_in).
The study's implied loss is its own rows: fuel × average engine efficiency
of conv-100kw (its shaft energy) less the positive wheel energy of the glider.
"""

from __future__ import annotations

import numpy as np

from ecus.plant.gearbox import overall_ratio, select_gear
from ecus.plant.glider import interval_power
from ecus.units import J_PER_WH, RPM_PER_RAD_PER_S
from ecus.vehicles import catalog
from hil.cycles import load_cycle
from hil.study.validation import load_targets

CYCLES = ("udds", "hwfet", "us06")


def _ts_loss_nm(d, torque_nm, rpm):
    return np.maximum(d.ts_c0_nm + d.ts_c1_nm * np.abs(torque_nm) / d.ts_t_ref_nm
                      + d.ts_c2_nm * (rpm - d.ts_s_ref_rpm) / d.ts_s_ref_rpm, 0.0)


def losses_wh_per_km(vehicle: str, cycle_name: str, dt_s: float = 0.01) -> dict[str, float]:
    """Shaft energy and driveline loss (Wh/km) of the three readings; ``positive`` is the wheel energy."""
    p = catalog.params(vehicle)
    d, gb, r = p.gearbox.driveline, p.gearbox, p.glider.wheel_radius_m
    c = load_cycle(cycle_name)
    t = np.arange(0.0, c.time_s[-1] + dt_s / 2, dt_s)
    v = np.interp(t, c.time_s, c.speed_m_per_s)
    dt, v_mean, force, power = interval_power(p.glider, t, v, np.interp(t, c.time_s, c.grade))
    km = float(np.sum(v_mean * dt)) / 1000.0
    go = power > 0.0
    dt, v_mean, force, power = dt[go], v_mean[go], force[go], power[go]
    gears = np.array([select_gear(gb, cycle_name, float(x), r, p.engine.redline_rad_per_s) for x in v_mean])
    ratio = np.array([overall_ratio(gb, int(g)) for g in gears])
    wheel = v_mean / r
    t_wheel = force * r
    out_side = _ts_loss_nm(d, t_wheel, wheel * RPM_PER_RAD_PER_S) * wheel
    # input side: T_in − loss(T_in, s_in) = T_wheel/ratio, loss linear in T_in: solved in closed form
    s_in = wheel * ratio * RPM_PER_RAD_PER_S
    a = d.ts_c0_nm + d.ts_c2_nm * (s_in - d.ts_s_ref_rpm) / d.ts_s_ref_rpm
    t_in = (t_wheel / ratio + a) / (1.0 - d.ts_c1_nm / d.ts_t_ref_nm)
    in_side = np.maximum(t_in * ratio - t_wheel, 0.0) * wheel
    p_out = power / 1000.0  # P_in − (C0 + C1 P_in + C2 P_in²) = P_out, the positive root
    qa, qb, qc = -d.pl_c2_per_kw, 1.0 - d.pl_c1, -d.pl_c0_kw - p_out
    p_in = (-qb + np.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)
    pl = (p_in - p_out) * 1000.0

    def per_km(x):
        return float(np.sum(x * dt)) / J_PER_WH / km

    return {"positive": per_km(power), "ts_output": per_km(out_side), "ts_input": per_km(in_side),
            "power_loss": per_km(pl)}


def implied_wh_per_km(vehicle: str, cycle_name: str) -> float:
    """The study's own: fuel × average engine efficiency − positive wheel energy of the glider."""
    ref = load_targets()
    row, glider = ref[vehicle][cycle_name], ref["glider"][cycle_name]
    return row["fuel_wh_per_km"] * row["avg_engine_eff_pct"] / 100.0 - glider["positive_wh_per_km"]


def main() -> None:
    print(f"{'cycle':<6} {'wheel+':>7} {'TS output':>16} {'TS input':>16} {'power-loss':>16} {'study implied':>16}")
    for name in CYCLES:
        x = losses_wh_per_km("conv-100kw", name)
        imp = implied_wh_per_km("conv-100kw", name)

        def cell(loss):
            return f"{loss:6.1f} ({100 * loss / (x['positive'] + loss):4.1f} %)"

        print(f"{name:<6} {x['positive']:7.1f} {cell(x['ts_output']):>16} {cell(x['ts_input']):>16} "
              f"{cell(x['power_loss']):>16} {imp:6.1f} ({100 * imp / (imp + x['positive']):4.1f} %)")


if __name__ == "__main__":
    main()
