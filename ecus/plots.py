"""Figures of a finished run: speed trace, wheel power, SOC, engine or motor operating points over
their efficiency maps.

matplotlib is imported inside the functions (Agg backend), so ``import ecus``
stays light and works without it. A run is anything shaped like the bench's
``RunResult`` (``RunLike``); nothing here imports ``hil``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ecus.plant import engine as eng
from ecus.plant import motor as mot
from ecus.units import KPH_PER_M_PER_S, RPM_PER_RAD_PER_S

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ecus.vehicles.params import VehicleParams

DPI = 120
MAX_POINTS = 5000


class RunLike(Protocol):
    vehicle: str
    cycle: str
    trace_misses: int
    metrics: Mapping[str, Any]
    history: Mapping[str, np.ndarray]


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _title(result: RunLike) -> str:
    return f"{result.vehicle} on {Path(result.cycle).name}: trace misses {result.trace_misses}"


def _save(fig, out: str | os.PathLike[str]) -> None:
    plt = _pyplot()
    try:
        fig.tight_layout()
        fig.savefig(out, dpi=DPI)
    finally:
        plt.close(fig)


def decimate(values: np.ndarray, max_points: int = MAX_POINTS) -> np.ndarray:
    """Every k-th sample, k the smallest step leaving at most ``max_points``."""
    return values[::max(1, math.ceil(len(values) / max_points))]


def speed_trace(ax: Axes, history: Mapping[str, np.ndarray]) -> None:
    """Cycle speed and achieved speed (km/h) over time. VDS's sample k is the speed at tick k+1."""
    t = history["t_s"]
    dt = t[1] - t[0] if len(t) > 1 else 0.0
    ax.plot(t, history["DRIVER.cycle_speed_m_per_s"] * KPH_PER_M_PER_S, color="0.6", lw=2.5, label="cycle")
    ax.plot(t + dt, history["VDS.speed_m_per_s"] * KPH_PER_M_PER_S, color="tab:blue", lw=1.0, label="achieved")
    ax.set(xlabel="time (s)", ylabel="speed (km/h)", xlim=(t[0], t[-1]))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")


def wheel_power_kw(history: Mapping[str, np.ndarray]) -> np.ndarray:
    """Net wheel power (kW) from the VDS wheel-energy accumulators."""
    energy_j = history["VDS.wheel_pos_j"] + history["VDS.wheel_neg_j"]
    return np.gradient(energy_j, history["t_s"]) / 1000.0


def _hide_time_labels(ax: Axes) -> None:
    """The upper of two time panels sharing the axis: no tick labels, no axis label."""
    ax.tick_params(labelbottom=False)
    ax.set_xlabel("")


def plot_glider(result: RunLike, out: str | os.PathLike[str]) -> None:
    """Speed trace and net wheel power of a glider run, as a PNG."""
    plt = _pyplot()
    h = result.history
    fig, (ax_v, ax_p) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    speed_trace(ax_v, h)
    _hide_time_labels(ax_v)
    ax_p.plot(h["t_s"], wheel_power_kw(h), color="tab:green", lw=1.0)
    ax_p.axhline(0.0, color="0.3", lw=0.8)
    ax_p.set(xlabel="time (s)", ylabel="net wheel power (kW)")
    ax_p.grid(alpha=0.3)
    fig.suptitle(_title(result))
    _save(fig, out)


def _eff(p: eng.EngineParams, torque_nm: float, speed_rad_per_s: float) -> float:
    if p.model == "power_loss":
        return torque_nm * speed_rad_per_s / eng.fuel_power_w(p, torque_nm, speed_rad_per_s, near_zero=False)
    return eng.efficiency(p, torque_nm, speed_rad_per_s)


def efficiency_map(p: eng.EngineParams, n_speed: int = 120, n_torque: int = 100
                   ) -> tuple[np.ndarray, np.ndarray, np.ma.MaskedArray]:
    """``(speed_rpm, torque_nm, eff)``: brake efficiency (0–1), rows torque, columns speed,
    over idle..redline and 0..peak WOT torque; masked (NaN) at zero torque and above WOT."""
    speed_rpm = np.linspace(p.idle_rpm, p.redline_rpm, n_speed)
    omegas = speed_rpm / RPM_PER_RAD_PER_S
    wot = np.array([eng.wot_torque_nm(p, w) for w in omegas])
    torque_nm = np.linspace(0.0, wot.max(), n_torque)
    eff = np.full((n_torque, n_speed), np.nan)
    for j, (w, t_max) in enumerate(zip(omegas, wot)):
        for i, t in enumerate(torque_nm):
            if 0.0 < t <= t_max:
                eff[i, j] = _eff(p, float(t), float(w))
    return speed_rpm, torque_nm, np.ma.masked_invalid(eff)


def efficiency_contours(ax: Axes, speed_rpm: np.ndarray, torque_nm: np.ndarray, pct: np.ma.MaskedArray,
                        bottom_pct: float, line_levels: tuple[float, ...], label: str) -> None:
    """Filled efficiency contours (2.5-point steps from ``bottom_pct`` to the peak), labelled white
    lines at ``line_levels`` below the peak and a colour bar: the map under an operating-point plot."""
    peak = float(pct.max())
    top = 2.5 * math.ceil(round(peak, 6) / 2.5)
    filled = ax.contourf(speed_rpm, torque_nm, pct, levels=np.arange(bottom_pct, top + 0.1, 2.5), cmap="viridis",
                         extend="min" if bottom_pct > 0.0 else "neither")
    lines = ax.contour(speed_rpm, torque_nm, pct, levels=[lv for lv in line_levels if lv < peak],
                       colors="white", linewidths=0.7)
    ax.clabel(lines, fmt="%g %%", fontsize=8)
    ax.get_figure().colorbar(filled, ax=ax, label=label)


GROUP_COLOURS = ("tab:blue", "tab:orange", "tab:red", "magenta", "cyan", "tab:gray")


def _scatter(ax: Axes, rpm: np.ndarray, torque: np.ndarray, name: str, colour: str, size: float,
             alpha: float) -> None:
    """One set of operating points, labelled with its name and sample count."""
    ax.scatter(rpm, torque, s=size, color=colour, alpha=alpha, edgecolors="none",
               label=f"{name} ({len(rpm)} samples)")


def operating_points(ax: Axes, speed_rpm: np.ndarray, torque_nm: np.ndarray, groups: np.ndarray | None = None,
                     group_names: Mapping[int, str] | None = None) -> None:
    """Operating points (decimated), one colour, or one colour per value of ``groups`` (e.g. HVSC mode
    1-5: the same colour for the same value in every figure)."""
    rpm, torque = decimate(speed_rpm), decimate(torque_nm)
    if groups is None:
        _scatter(ax, rpm, torque, "operating points", "tab:red", 6, 0.35)
        return
    g = decimate(groups)
    for k in np.unique(g):
        sel = g == k
        name = (group_names or {}).get(int(k), str(int(k)))
        _scatter(ax, rpm[sel], torque[sel], name, GROUP_COLOURS[(int(k) - 1) % len(GROUP_COLOURS)], 7, 0.6)


def operating_map(ax: Axes, p: eng.EngineParams, history: Mapping[str, np.ndarray], node: str = "ECM",
                  groups: np.ndarray | None = None, group_names: Mapping[int, str] | None = None,
                  line: tuple[np.ndarray, np.ndarray, str] | None = None) -> None:
    """Engine operating points (from ``node``'s history, while it turns) over efficiency contours and the
    WOT line; optionally coloured by ``groups`` and with a ``(speed_rpm, torque_nm, label)`` line."""
    speed_rpm, torque_nm, eff = efficiency_map(p)
    efficiency_contours(ax, speed_rpm, torque_nm, 100.0 * eff, 0.0, (10, 20, 25, 30, 32, 34, 36, 38),
                        "brake efficiency (%)")
    wot = [eng.wot_torque_nm(p, s / RPM_PER_RAD_PER_S) for s in speed_rpm]
    ax.plot(speed_rpm, wot, color="black", lw=2.0, label="WOT torque")
    if line is not None:
        ax.plot(line[0], line[1], color="black", lw=1.4, ls="--", label=line[2])
    running = history[f"{node}.speed_rad_per_s"] > 0.0
    operating_points(ax, history[f"{node}.speed_rad_per_s"][running] * RPM_PER_RAD_PER_S,
                     history[f"{node}.torque_nm"][running], None if groups is None else groups[running], group_names)
    ax.set(xlabel="engine speed (rpm)", ylabel="engine torque to driveline (N·m, accessory excluded)",
           xlim=(0.0, p.redline_rpm * 1.03), ylim=(0.0, max(wot) * 1.22),
           title=f"engine operating points, {p.model.replace('_', '-')} fuel model, calibration {p.calibration}")
    ax.legend(loc="upper right", fontsize=8)


def plot_conventional(params: VehicleParams, result: RunLike, out: str | os.PathLike[str]) -> None:
    """Speed trace, gear and engine operating map of a conventional run, as a PNG."""
    plt = _pyplot()
    h = result.history
    fig = plt.figure(figsize=(10, 10))
    grid = fig.add_gridspec(3, 1, height_ratios=(1.0, 0.55, 1.8))
    ax_v = fig.add_subplot(grid[0])
    ax_g = fig.add_subplot(grid[1], sharex=ax_v)
    speed_trace(ax_v, h)
    ax_g.step(h["t_s"], h["TCM.gear"], where="post", color="tab:purple", lw=1.0)
    n_gears = len(params.gearbox.ratios)
    ax_g.set(xlabel="time (s)", ylabel="gear", yticks=range(1, n_gears + 1), ylim=(0.5, n_gears + 0.5))
    ax_g.grid(alpha=0.3)
    operating_map(fig.add_subplot(grid[2]), params.engine, h)
    m = result.metrics
    extra = "".join(fmt.format(m[key]) for key, fmt in
                    (("mpgge", ", {:.1f} mpgge"), ("avg_engine_eff_pct", ", mean engine efficiency {:.1f} %")) if key in m)
    fig.suptitle(_title(result) + extra)
    _save(fig, out)


def motor_efficiency_map(p: mot.MotorParams, n_speed: int = 120, n_torque: int = 121
                         ) -> tuple[np.ndarray, np.ndarray, np.ma.MaskedArray]:
    """``(speed_rpm, torque_nm, eff)``: machine efficiency (0–1, propel above zero torque, regen
    below), rows torque (−T_max..T_max), columns speed (0..ω_max); masked outside the envelope, at
    zero torque or speed, and in the regen corner (where the machine draws power while braking)."""
    omegas = np.linspace(0.0, p.speed_max_rad_per_s, n_speed)
    torque_nm = np.linspace(-p.torque_max_nm, p.torque_max_nm, n_torque)
    eff = mot.efficiency(p, torque_nm[:, None], omegas[None, :])
    outside = np.abs(torque_nm)[:, None] > mot.torque_max_curve_nm(p, omegas)[None, :] + 1e-9
    return omegas * RPM_PER_RAD_PER_S, torque_nm, np.ma.masked_where(outside | ~(eff > 0.0), eff)


def motor_operating_map(ax: Axes, p: mot.MotorParams, history: Mapping[str, np.ndarray]) -> None:
    """Motor operating points (decimated) over efficiency contours and the torque envelope."""
    speed_rpm, torque_nm, eff = motor_efficiency_map(p)
    efficiency_contours(ax, speed_rpm, torque_nm, 100.0 * eff, 40.0, (50, 60, 70, 75, 80, 85, 88, 90, 92, 94, 96),
                        "machine + inverter efficiency (%)")
    envelope = mot.torque_max_curve_nm(p, speed_rpm / RPM_PER_RAD_PER_S)
    ax.plot(speed_rpm, envelope, color="black", lw=2.0, label="torque limit")
    ax.plot(speed_rpm, -envelope, color="black", lw=2.0)
    ax.axhline(0.0, color="0.3", lw=0.6)
    operating_points(ax, history["MCU.speed_rad_per_s"] * RPM_PER_RAD_PER_S, history["MCU.torque_nm"])
    ax.set(xlabel="motor speed (rpm)", ylabel="motor torque (N·m, − = regenerating)",
           xlim=(0.0, speed_rpm[-1] * 1.02), ylim=(-p.torque_max_nm * 1.15, p.torque_max_nm * 1.15),
           title=f"motor operating points: {p.torque_max_nm:g} N·m, {p.power_max_kw:g} kW, loss map scaled "
                 f"×{p.loss_scale:.3f} from {p.loss_torque_ref_nm:g} N·m")
    ax.legend(loc="upper right", fontsize=8)


def soc_panel(ax: Axes, params: VehicleParams, t_s: np.ndarray, soc: np.ndarray,
              levels: tuple[tuple[float, str], ...] = ()) -> None:
    """SOC (%) over time with the battery window's edges and other ``(level, name)`` lines."""
    b = params.battery
    ax.plot(t_s, 100.0 * soc, color="tab:orange", lw=1.2, label="SOC")
    for level, name in ((b.soc_max, "window top"), (b.soc_min, "window bottom"), *levels):
        ax.axhline(100.0 * level, color="0.4", lw=0.8, ls="--")
        ax.annotate(f"{name} {100 * level:g} %", (t_s[0], 100.0 * level), fontsize=8, color="0.3",
                    xytext=(2, 2), textcoords="offset points")
    pct = 100.0 * soc
    span = max(float(pct.max() - pct.min()), 1.0)
    ax.set(xlabel="time (s)", ylabel="state of charge (%)",
           ylim=(max(0.0, float(pct.min()) - 0.3 * span), min(100.0, float(pct.max()) + 0.3 * span)))
    ax.grid(alpha=0.3)


def plot_electric(params: VehicleParams, result: RunLike, out: str | os.PathLike[str]) -> None:
    """Speed trace, SOC and the motor's operating map of an electric run, as a PNG."""
    plt = _pyplot()
    h = result.history
    fig = plt.figure(figsize=(10, 11))
    grid = fig.add_gridspec(3, 1, height_ratios=(1.0, 0.7, 1.9))
    ax_v = fig.add_subplot(grid[0])
    ax_s = fig.add_subplot(grid[1], sharex=ax_v)
    speed_trace(ax_v, h)
    _hide_time_labels(ax_v)
    soc_panel(ax_s, params, h["t_s"], h["BMS.soc"])
    motor_operating_map(fig.add_subplot(grid[2]), params.motor, h)
    m = result.metrics
    extra = "".join(fmt.format(m[key]) for key, fmt in
                    (("battery_dc_wh_per_km", ", {:.1f} Wh/km DC"), ("soc_end", ", final SOC {:.1%}"))
                    if m.get(key) is not None)
    fig.suptitle(_title(result) + extra)
    _save(fig, out)


def _strategy_levels(params: VehicleParams) -> tuple[tuple[float, str], ...]:
    if params.parallel is not None:
        return ((params.parallel.soc_low, "SOC low"), (params.parallel.soc_high, "SOC high"))
    c = params.hvsc.genset
    return ((c.soc_on, "genset on"), (c.soc_off, "genset off")) if params.hvsc.strategy == "thermostatic" \
        else ((c.soc_on, "SOC_min"),)


def _hybrid_figure(plt, params: VehicleParams, h):
    """A hybrid's figure: the speed trace over the SOC panel (with the strategy's levels), and the grid's
    third row left for the engine map. Returns ``(figure, grid, SOC axes)``."""
    fig = plt.figure(figsize=(10, 12))
    grid = fig.add_gridspec(3, 1, height_ratios=(1.0, 0.8, 1.8))
    ax_v = fig.add_subplot(grid[0])
    ax_s = fig.add_subplot(grid[1], sharex=ax_v)
    speed_trace(ax_v, h)
    _hide_time_labels(ax_v)
    soc_panel(ax_s, params, h["t_s"], h["BMS.soc"], _strategy_levels(params))
    return fig, grid, ax_s


def plot_series(params: VehicleParams, result: RunLike, out: str | os.PathLike[str]) -> None:
    """Speed trace, SOC with the genset's power, and the genset's engine operating points, as a PNG."""
    plt = _pyplot()
    h = result.history
    fig, grid, ax_s = _hybrid_figure(plt, params, h)
    ax_p = ax_s.twinx()
    ax_p.fill_between(h["t_s"], -h["GCU.dc_w"] / 1000.0, color="tab:green", alpha=0.25, lw=0.0,
                      label="genset electrical power")
    ax_p.set_ylabel("genset electrical power (kW)", color="tab:green")
    operating_map(fig.add_subplot(grid[2]), params.engine, h, node="GCU")
    m = result.metrics
    extra = "".join(fmt.format(m[key]) for key, fmt in
                    (("fuel_wh_per_km", ", {:.0f} Wh/km fuel"), ("charge_balance_pct", ", net battery {:+.1f} % of fuel"),
                     ("avg_genset_eff_pct", ", genset {:.1f} %")) if m.get(key) is not None)
    fig.suptitle(f"{_title(result)}, {params.hvsc.strategy.replace('_', '-')}{extra}")
    _save(fig, out)


def repeat_phases(distances_km: Sequence[float], cd_range_km: float, tol_km: float = 1e-6) -> list[str]:
    """Per cycle repeat of a CD sequence: ``"CD"`` (driven before the CD range ends), ``"CD→CS"``
    (the repeat in which it ends) or ``"CS"`` (after it)."""
    phases, start = [], 0.0
    for d in distances_km:
        end = start + d
        phases.append("CD" if end <= cd_range_km + tol_km else "CS" if start >= cd_range_km - tol_km else "CD→CS")
        start = end
    return phases


PHASE_COLOURS = {"CD": "tab:blue", "CD→CS": "tab:purple", "CS": "tab:orange"}


def plot_j1711(params: VehicleParams, cycle: str, runs, out: str | os.PathLike[str]) -> None:
    """J1711-style figure of a plug-in: fuel and electricity (Wh/km) per cycle repeat, each repeat
    marked charge depleting (CD), the one where CD ends (CD→CS) or charge sustaining (CS), and the
    SOC over the whole sequence with the same phases shaded. ``runs`` is a ``charge.DepletingRuns``."""
    plt = _pyplot()
    fig, (ax_e, ax_s) = plt.subplots(2, 1, figsize=(10, 8))
    k = np.arange(1, len(runs.repeats) + 1)
    fuel = [r.metrics["fuel_wh_per_km"] for r in runs.repeats]
    elec = [r.metrics["net_battery_wh_per_km"] for r in runs.repeats]
    phases = repeat_phases([r.metrics["distance_km"] for r in runs.repeats], runs.cd_range_km)
    for x, phase in zip(k, phases):
        ax_e.axvspan(x - 0.5, x + 0.5, color=PHASE_COLOURS[phase], alpha=0.08, lw=0)
    ax_e.bar(k - 0.2, fuel, 0.4, color="tab:red", label="fuel (Wh/km)")
    ax_e.bar(k + 0.2, elec, 0.4, color="tab:blue", label="battery DC, net (Wh/km)")
    ax_e.axhline(0.0, color="0.3", lw=0.8)
    ax_e.set(xlabel=f"{cycle} repeat", ylabel="energy per km (Wh/km)", xticks=k,
             xticklabels=[f"{x}\n{p}" for x, p in zip(k, phases)])
    for phase, colour in PHASE_COLOURS.items():
        if phase in phases:
            ax_e.bar([0], [0], color=colour, alpha=0.15, label=f"{phase} repeat")
    ax_e.set_xlim(0.5, len(k) + 0.5)
    ax_e.grid(alpha=0.3, axis="y")
    ax_e.legend(loc="upper left", fontsize=8)
    offsets = np.cumsum([0.0] + [float(r.history["t_s"][-1]) for r in runs.repeats[:-1]])
    t = np.concatenate([r.history["t_s"] + o for r, o in zip(runs.repeats, offsets)])
    soc = np.concatenate([r.history["BMS.soc"] for r in runs.repeats])
    soc_panel(ax_s, params, t, soc, _strategy_levels(params))
    ends = list(offsets[1:]) + [float(t[-1])]
    for start, end, phase in zip(offsets, ends, phases):
        ax_s.axvspan(start, end, color=PHASE_COLOURS[phase], alpha=0.08, lw=0)
        ax_s.text((start + end) / 2, 1.0, phase, transform=ax_s.get_xaxis_transform(), ha="center", va="bottom",
                  fontsize=8, color=PHASE_COLOURS[phase])
    fig.suptitle(f"{params.name} on repeated {cycle}: CD range {runs.cd_range_km:.1f} km "
                 f"({runs.battery_dc_wh / runs.cd_range_km:.0f} Wh/km DC), then charge sustaining")
    _save(fig, out)


MODE_NAMES = {1: "mode 1 electric", 2: "mode 2 min-BSFC + charge", 3: "mode 3 engine first",
              4: "mode 4 motor first", 5: "mode 5 braking > 5 s"}


def plot_parallel(params: VehicleParams, result: RunLike, out: str | os.PathLike[str]) -> None:
    """Speed trace, SOC with the HVSC mode, and the engine's operating points on its efficiency map with
    the minimum-BSFC line, coloured by mode, as a PNG."""
    from ecus.hvsc.parallel_modes import min_bsfc_line

    plt = _pyplot()
    h = result.history
    fig, grid, ax_s = _hybrid_figure(plt, params, h)
    ax_m = ax_s.twinx()
    ax_m.step(h["t_s"], h["HVSC.mode"], where="post", color="tab:purple", lw=0.6, alpha=0.7)
    ax_m.set(ylabel="HVSC mode", yticks=range(1, 6), ylim=(0.5, 5.5))
    line = min_bsfc_line(params.engine)
    operating_map(fig.add_subplot(grid[2]), params.engine, h, groups=h["HVSC.mode"], group_names=MODE_NAMES,
                  line=(line.speed_rad_per_s * RPM_PER_RAD_PER_S, line.torque_nm, "minimum-BSFC line"))
    m = result.metrics
    extra = "".join(fmt.format(m[key]) for key, fmt in
                    (("fuel_wh_per_km", ", {:.0f} Wh/km fuel"), ("charge_balance_pct", ", net battery {:+.1f} % of fuel"),
                     ("avg_engine_eff_pct", ", engine {:.1f} %")) if m.get(key) is not None)
    fig.suptitle(f"{_title(result)}{extra}")
    _save(fig, out)
