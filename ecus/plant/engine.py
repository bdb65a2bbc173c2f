"""The engine (docs/models.md §2, §3) as pure functions, and the ECM ECU.

Two fuel models share one WOT torque curve:
- ``power_loss``: fuel power = P + C0 + C1·P + C2·P² (kW, P = shaft output);
- ``torque_speed``: fuel power = T·ω / η(bmep), η = η_ind·bmep/(bmep + fmep)
  below the bmep of peak efficiency and the peak efficiency above it.
Near-zero output (idle and deceleration, no fuel cut) burns the study's idle
rate, 0.15 g/s of E10 for its 1.512 L engine, scaled with displacement, the
same fuel energy rate for every fuel. ``calibration`` names a per-family correction of the
torque-speed fuel model (``CALIBRATIONS``), a function of bmep only: ``none``
is the equations as published; ``e10_si`` and ``b20_cidi`` add part-load
friction and a full-load enrichment, each fitted once on its family's
reference car (conv-100kw, diesel-78kw) and used unchanged for every size,
vehicle and cycle (docs/calibration.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

from ecus.frames import Frames, Layout
from ecus.params import check_range
from ecus.plant.fuels import fuel
from ecus.supervision import RampTo, Reaction
from ecus.units import RPM_PER_RAD_PER_S

MODELS = ("power_loss", "torque_speed")


@dataclass(frozen=True)
class EngineCalibration:
    """Correction of the torque-speed fuel model for one engine family, a function of bmep only
    (the study, 3.3: "engine efficiency is only a function of torque and not speed") that keeps the
    family's stated peak efficiency (Tables 3-3, 5-2) at and above the bmep of peak efficiency.

    Part load: ``fmep_offset_kpa`` is added to fmep0 at zero load, fading linearly to nothing at the bmep
    of peak efficiency (the study's idle fuel is 1.7 × the equation's, docs/models.md §3). Full load: above
    ``derate_bmep_start`` (a fraction of the bmep at peak torque, the same for every size of the family;
    no lower than the bmep of peak efficiency, so the peak survives) fuel rises linearly to
    ×(1 + ``derate_at_peak_bmep``) at peak-torque bmep (enrichment; 0.3, λ ≈ 0.77, the richest we allow).
    """

    fmep_offset_kpa: float = 0.0
    derate_bmep_start: float = 1.0
    derate_at_peak_bmep: float = 0.0


#: fitted by docs/calibration/fit_engine.py, each on its family's reference car in targets.yaml
CALIBRATIONS: dict[str, EngineCalibration] = {
    "none": EngineCalibration(),
    "e10_si": EngineCalibration(fmep_offset_kpa=80.0, derate_bmep_start=0.86, derate_at_peak_bmep=0.3),
    "b20_cidi": EngineCalibration(fmep_offset_kpa=-130.0, derate_bmep_start=0.94, derate_at_peak_bmep=0.05),
}


@dataclass(frozen=True)
class EngineParams:
    """A base engine and its scale ``scale`` (torque, power and displacement × scale; speeds kept)."""

    model: str
    fuel: str
    peak_torque_nm: float
    peak_torque_rpm: float
    peak_power_kw: float
    peak_power_rpm: float
    redline_rpm: float
    idle_rpm: float
    displacement_l: float
    idle_torque_fraction: float = 0.6       # WOT torque at idle / peak torque
    scale: float = 1.0
    eta_ind: float = 0.0                    # torque-speed model
    fmep0_kpa: float = 0.0
    peak_eff: float = 0.0
    bmep_peak_eff_kpa: float = 0.0
    pl_c0_kw: float = 0.0                   # power-loss model
    pl_c1: float = 0.0
    pl_c2_per_kw: float = 0.0
    idle_fuel_ref_g_per_s: float = 0.15         # the study's idle/decel rate (E10) ...
    idle_fuel_ref_displacement_l: float = 1.512  # ... of its 1.512 L engine, scaled with displacement
    calibration: str = "none"

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"model: expected one of {', '.join(MODELS)}, got {self.model!r}")
        try:
            fuel(self.fuel)
        except ValueError as exc:
            raise ValueError(f"fuel: {exc}") from None
        if self.calibration not in CALIBRATIONS:
            raise ValueError(f"calibration: expected one of {', '.join(CALIBRATIONS)}, got {self.calibration!r}")
        for name in ("peak_torque_nm", "peak_torque_rpm", "peak_power_kw", "peak_power_rpm", "redline_rpm",
                     "idle_rpm", "displacement_l", "scale"):
            check_range(name, getattr(self, name), lo=0.0, lo_open=True)
        check_range("idle_torque_fraction", self.idle_torque_fraction, lo=0.0, hi=1.0)
        if not self.idle_rpm < self.peak_torque_rpm <= self.peak_power_rpm <= self.redline_rpm:
            raise ValueError("idle_rpm < peak_torque_rpm <= peak_power_rpm <= redline_rpm must hold")
        if self.model == "torque_speed":
            for name in ("eta_ind", "peak_eff"):
                check_range(name, getattr(self, name), lo=0.0, hi=1.0, lo_open=True)
            for name in ("fmep0_kpa", "bmep_peak_eff_kpa"):
                check_range(name, getattr(self, name), lo=0.0, lo_open=True)
        check_range("idle_fuel_ref_g_per_s", self.idle_fuel_ref_g_per_s, lo=0.0)
        check_range("idle_fuel_ref_displacement_l", self.idle_fuel_ref_displacement_l, lo=0.0, lo_open=True)

    @property
    def displacement_scaled_l(self) -> float:
        return self.displacement_l * self.scale

    @property
    def redline_rad_per_s(self) -> float:
        return self.redline_rpm / RPM_PER_RAD_PER_S

    @property
    def idle_rad_per_s(self) -> float:
        return self.idle_rpm / RPM_PER_RAD_PER_S


def wot_torque_nm(p: EngineParams, speed_rad_per_s: float) -> float:
    """Wide-open-throttle torque: linear from ``idle_torque_fraction``·T_pk at idle to T_pk at its speed,
    linear to T(P_pk) at peak-power speed, constant power to redline, zero 100 rpm above it. A power-loss
    engine has no torque curve: constant peak power from idle (at least the idle torque) to redline."""
    rpm = speed_rad_per_s * RPM_PER_RAD_PER_S
    if p.model == "power_loss" and rpm <= p.redline_rpm:
        # no torque curve: the maximum power at any speed (docs/models.md §10 rev., the study's power-loss car)
        return p.peak_power_kw * 1000.0 * p.scale / max(speed_rad_per_s, p.idle_rad_per_s)
    t_pk = p.peak_torque_nm * p.scale
    t_ppk = p.peak_power_kw * 1000.0 * p.scale / (p.peak_power_rpm / RPM_PER_RAD_PER_S)
    if rpm <= p.idle_rpm:
        return p.idle_torque_fraction * t_pk
    if rpm <= p.peak_torque_rpm:
        return t_pk * (p.idle_torque_fraction + (1 - p.idle_torque_fraction)
                       * (rpm - p.idle_rpm) / (p.peak_torque_rpm - p.idle_rpm))
    if rpm <= p.peak_power_rpm:
        return t_pk + (t_ppk - t_pk) * (rpm - p.peak_torque_rpm) / max(p.peak_power_rpm - p.peak_torque_rpm, 1e-9)
    power_w = p.peak_power_kw * 1000.0 * p.scale
    if rpm <= p.redline_rpm:
        return power_w / speed_rad_per_s
    return max(0.0, power_w / speed_rad_per_s * (1.0 - (rpm - p.redline_rpm) / 100.0))


def bmep_kpa(p: EngineParams, torque_nm: float) -> float:
    """Brake mean effective pressure of a 4-stroke: 4π·T / V_d (kPa with T in N·m and V_d in L)."""
    return 4.0 * math.pi * torque_nm / p.displacement_scaled_l


def efficiency(p: EngineParams, torque_nm: float, speed_rad_per_s: float,
               cal: EngineCalibration | None = None) -> float:
    """Brake efficiency at a positive torque (torque-speed model), with the engine's calibration; a
    function of bmep alone (``speed_rad_per_s`` is kept for the callers' one signature)."""
    cal = CALIBRATIONS[p.calibration] if cal is None else cal
    bmep = bmep_kpa(p, torque_nm)
    if bmep >= p.bmep_peak_eff_kpa:
        eta = p.peak_eff
    else:
        fmep = p.fmep0_kpa + cal.fmep_offset_kpa * (1.0 - bmep / p.bmep_peak_eff_kpa)
        eta = min(p.peak_eff, p.eta_ind * bmep / (bmep + fmep))
    if cal.derate_at_peak_bmep:
        load = torque_nm / (p.peak_torque_nm * p.scale)   # bmep / bmep at peak torque
        excess = (load - cal.derate_bmep_start) / (1.0 - cal.derate_bmep_start)
        if excess > 0.0:
            eta /= 1.0 + cal.derate_at_peak_bmep * min(excess, 1.0)
    return eta


def idle_fuel_w(p: EngineParams) -> float:
    """Fuel power at near-zero output (W): a power-loss engine's C0 (docs/models.md §2: "with zero output the
    engine still burns C0"); a torque-speed engine the study's idle/deceleration rate, the same energy
    rate for every fuel."""
    if p.model == "power_loss":
        return 1000.0 * p.pl_c0_kw
    e10 = fuel("E10")
    rate_g_per_s = p.idle_fuel_ref_g_per_s * p.displacement_scaled_l / p.idle_fuel_ref_displacement_l
    assert e10.lhv_wh_per_kg is not None
    return rate_g_per_s * e10.lhv_wh_per_kg * 3.6


def fuel_power_w(p: EngineParams, torque_nm: float, speed_rad_per_s: float, near_zero: bool,
                 cal: EngineCalibration | None = None) -> float:
    """Fuel power (W, lower heating value) for a shaft torque (accessory included) at a speed."""
    if near_zero:
        return idle_fuel_w(p)
    if p.model == "power_loss":
        kw = max(torque_nm * speed_rad_per_s, 0.0) / 1000.0
        return 1000.0 * (kw + p.pl_c0_kw + p.pl_c1 * kw + p.pl_c2_per_kw * kw * kw)
    if torque_nm <= 0.0:
        return idle_fuel_w(p)
    return torque_nm * speed_rad_per_s / efficiency(p, torque_nm, speed_rad_per_s, cal)


def fuel_powers_on_w(p: EngineParams, torques_nm: Sequence[float], speed_rad_per_s: float,
                     cal: EngineCalibration | None = None) -> list[float]:
    """``fuel_power_w`` (W, ``near_zero`` False) of many shaft torques (N·m) at one speed (rad/s), the
    constants worked out once: element by element the same arithmetic in the same order, the same floats
    (an HVSC pricing candidates each tick; a numpy version is slower on a dozen)."""
    w = speed_rad_per_s
    if p.model == "power_loss":
        c0, c1, c2 = p.pl_c0_kw, p.pl_c1, p.pl_c2_per_kw
        return [1000.0 * (kw + c0 + c1 * kw + c2 * kw * kw) for kw in (max(t * w, 0.0) / 1000.0 for t in torques_nm)]
    cal = CALIBRATIONS[p.calibration] if cal is None else cal
    k_bmep, disp, bmep_pk, peak = 4.0 * math.pi, p.displacement_scaled_l, p.bmep_peak_eff_kpa, p.peak_eff
    idle, t_pk, start, derate = idle_fuel_w(p), p.peak_torque_nm * p.scale, cal.derate_bmep_start, cal.derate_at_peak_bmep
    out = []
    for t in torques_nm:
        if t <= 0.0:
            out.append(idle)
            continue
        bmep = k_bmep * t / disp
        if bmep >= bmep_pk:
            eta = peak
        else:
            fmep = p.fmep0_kpa + cal.fmep_offset_kpa * (1.0 - bmep / bmep_pk)
            eta = min(peak, p.eta_ind * bmep / (bmep + fmep))
        if derate:
            excess = (t / t_pk - start) / (1.0 - start)
            if excess > 0.0:
                eta /= 1.0 + derate * min(excess, 1.0)
        out.append(t * w / eta)
    return out


def fuel_rate_g_per_s(p: EngineParams, fuel_power: float) -> float:
    lhv = fuel(p.fuel).lhv_wh_per_kg
    assert lhv is not None
    return fuel_power / (lhv * 3.6)


@dataclass
class EngineState:
    speed_rad_per_s: float = 0.0
    torque_nm: float = 0.0        # delivered to the driveline (accessory excluded)
    fuel_w: float = 0.0
    fuel_j: float = 0.0
    shaft_j: float = 0.0          # to the driveline
    accessory_j: float = 0.0
    idle_s: float = 0.0           # near-zero output at rest
    decel_s: float = 0.0          # near-zero output while moving


OFF, RUNNING, IDLE = 0, 3, 2


class EngineEcu:
    """ECM node: delivers the requested torque within WOT, burns fuel, reports speed, limits, fuel rate.

    Engine speed is the gearbox input speed the TCM reports (idle speed while
    the launch device slips). ``accessory_w`` is a mechanical load on the shaft.
    """

    node = "ECM"
    period_s = 0.01
    tx: ClassVar[Layout] = {"ECM_Status": ("EngineSpeed", "EngineTorque", "EngineState"),
                            "ECM_Limits": ("EngineTorqueMax", "EngineTorqueMin"),
                            "ECM_Fuel": ("FuelRate", "FuelPower")}
    rx: ClassVar[Layout] = {"HVSC_EngineCmd": ("EngineTorqueReq", "EngineOnReq"), "TCM_Status": ("InputSpeed",),
                            "VDS_Status": ("VehicleSpeed",)}

    def __init__(self, params: EngineParams, accessory_w: float) -> None:
        self.p = params
        self.accessory_w = accessory_w
        #: a lost command (``ecus.supervision``): no torque asked, so the engine idles; on/off holds
        self.command_reactions: dict[str, Reaction] = {
            "HVSC_EngineCmd": Reaction("engine to idle torque", {"EngineTorqueReq": RampTo(0.0, math.inf)})}
        self.state = EngineState()
        self._out: Frames = {"ECM_Status": {}, "ECM_Limits": {"EngineTorqueMin": 0.0}, "ECM_Fuel": {}}

    def step(self, t_s: float, rx) -> dict:
        p, s, dt = self.p, self.state, self.period_s
        cmd = rx["HVSC_EngineCmd"]
        on = cmd["EngineOnReq"] >= 1
        omega = max(rx["TCM_Status"]["InputSpeed"] / RPM_PER_RAD_PER_S, p.idle_rad_per_s) if on else 0.0
        acc_nm = self.accessory_w / omega if omega > 0 else 0.0
        t_max = max(wot_torque_nm(p, omega) - acc_nm, 0.0) if on else 0.0
        req = cmd["EngineTorqueReq"]
        torque = 0.0 if req <= 0.0 else (t_max if req > t_max else req)
        near_zero = torque <= 0.0
        fuel_w = fuel_power_w(p, torque + acc_nm, omega, near_zero) if on else 0.0
        s.speed_rad_per_s, s.torque_nm, s.fuel_w = omega, torque, fuel_w
        s.fuel_j += fuel_w * dt
        s.shaft_j += torque * omega * dt
        s.accessory_j += self.accessory_w * dt if on else 0.0
        if on and near_zero:
            if rx["VDS_Status"]["VehicleSpeed"] > 0.0:
                s.decel_s += dt
            else:
                s.idle_s += dt
        status = self._out["ECM_Status"]
        status["EngineSpeed"] = omega * RPM_PER_RAD_PER_S
        status["EngineTorque"] = torque
        status["EngineState"] = (IDLE if near_zero else RUNNING) if on else OFF
        self._out["ECM_Limits"]["EngineTorqueMax"] = t_max
        fuel_msg = self._out["ECM_Fuel"]
        fuel_msg["FuelRate"] = fuel_rate_g_per_s(p, fuel_w)
        fuel_msg["FuelPower"] = fuel_w / 1000.0
        return self._out

    def snapshot(self) -> dict[str, float]:
        s = self.state
        return {"speed_rad_per_s": s.speed_rad_per_s, "torque_nm": s.torque_nm, "fuel_w": s.fuel_w,
                "fuel_j": s.fuel_j, "shaft_j": s.shaft_j, "accessory_j": s.accessory_j,
                "idle_s": s.idle_s, "decel_s": s.decel_s}
