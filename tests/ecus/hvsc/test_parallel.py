"""The parallel HVSCs on frames made up here: mode 5 only after 5 s of braking, the engine's 10 kW
floor, the modes of docs/models.md §11, the minimum-BSFC line; the ECMS HVSC (``parallel_ecms``): battery
energy priced by the equivalence factor and the SOC, the floor, braking with the engine off at once."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from ecus.hvsc import parallel_modes as pm
from ecus.hvsc.parallel import ParallelHvsc
from ecus.hvsc.parallel_ecms import EcmsParallelHvsc, equivalence
from ecus.plant import engine as eng
from ecus.units import KPH_PER_M_PER_S, RPM_PER_RAD_PER_S
from ecus.vehicles import catalog
from ecus.vehicles.loader import VehicleFileError, build

DT = 0.01


def hvsc(name: str = "pttr-hev", cycle: str = "udds") -> ParallelHvsc:
    p = catalog.params(name)
    return ParallelHvsc(p.hvsc, p.parallel, p.brakes, p.glider.mass_kg, p.engine, p.gearbox, p.motor,
                        p.reducer.ratio if p.reducer else None, p.glider.wheel_radius_m, p.accessory_w, cycle)


def frames(speed_kph: float, app: float = 0.0, bpp: float = 0.0, soc_pct: float = 55.0,
           motor_nm: float = 130.0, motor_rpm: float | None = None) -> dict:
    rpm = speed_kph / KPH_PER_M_PER_S / 0.32 * 7.05 * RPM_PER_RAD_PER_S if motor_rpm is None else motor_rpm
    return {"DRIVER_Pedals": {"AccelPedalPos": app, "BrakePedalPos": bpp},
            "MCU_Limits": {"MotorTorqueMaxPropel": motor_nm, "MotorTorqueMaxRegen": motor_nm},
            "MCU_Status": {"MotorSpeed": rpm},
            "BMS_Limits": {"DischargePowerLimit": 32.0, "ChargePowerLimit": 32.0},
            "VDS_Status": {"VehicleSpeed": speed_kph},
            "BMS_Status": {"SOC": soc_pct},
            "ECM_Status": {"EngineTorque": 0.0, "EngineSpeed": 0.0}}  # 0: the floor at the gear's speed


def drive(h: ParallelHvsc, seconds: float, t0: float = 0.0, **kw) -> list[int]:
    modes = []
    for i in range(round(seconds / DT)):
        out = h.step(t0 + i * DT, frames(**kw))
        modes.append(out["HVSC_DriveCmd"]["HvscMode"])
    return modes


def test_mode_5_is_entered_after_5_s_of_braking_and_only_then():
    h = hvsc()
    drive(h, 2.0, speed_kph=50.0, app=5.0, soc_pct=45.0)           # SOC low: the engine is on (mode 2)
    assert h.mode == pm.BSFC_LOAD and h.engine_nm > 0.0
    modes = np.array(drive(h, 7.0, t0=2.0, speed_kph=50.0, bpp=30.0, soc_pct=45.0))
    t_brake = (np.arange(len(modes)) + 1) * DT                       # braking time after each tick
    assert np.all(modes[t_brake <= 5.0 + 1e-9] == pm.BSFC_LOAD)       # the propelling mode goes on
    assert np.all(modes[t_brake > 5.0 + 1e-9 + DT] == pm.BRAKING)
    first = t_brake[np.argmax(modes == pm.BRAKING)]
    assert 5.0 < first <= 5.0 + 2 * DT
    out = h.step(9.0, frames(50.0, bpp=30.0, soc_pct=45.0))
    assert out["HVSC_EngineCmd"]["EngineOnReq"] == 0 and out["HVSC_MotorCmd"]["MotorTorqueReq"] < 0.0


def test_braking_shorter_than_5_s_never_enters_mode_5():
    h = hvsc()
    t = 0.0
    for _ in range(4):
        drive(h, 1.0, t0=t, speed_kph=40.0, app=20.0, soc_pct=45.0)
        modes = drive(h, 4.9, t0=t + 1.0, speed_kph=40.0, bpp=20.0, soc_pct=45.0)
        assert pm.BRAKING not in modes
        t += 5.9


def test_mode_5_brakes_regen_first_then_friction():
    h = hvsc()
    drive(h, 6.0, speed_kph=60.0, bpp=10.0)
    out = h.step(6.0, frames(60.0, bpp=10.0))
    k_m = 7.05 / 0.32
    demand_n = 0.1 * h.brake_max_n
    regen_n = -out["HVSC_MotorCmd"]["MotorTorqueReq"] * k_m
    assert regen_n == pytest.approx(0.85 * demand_n, rel=1e-6)      # within the machine's limit here
    assert out["HVSC_BrakeCmd"]["FrictionBrakeReq"] == pytest.approx(demand_n - regen_n, rel=1e-6)
    drive(h, 1.0, t0=7.0, speed_kph=60.0, bpp=80.0)                  # a hard stop: the machine saturates
    out = h.step(8.0, frames(60.0, bpp=80.0))
    assert out["HVSC_MotorCmd"]["MotorTorqueReq"] == pytest.approx(-h.torque_limits_nm[1])
    assert out["HVSC_BrakeCmd"]["FrictionBrakeReq"] > 0.5 * 0.8 * h.brake_max_n


@pytest.mark.parametrize("name", ["pttr-hev", "pttr-phev", "pttr-phev-b20"])
def test_the_engine_never_runs_below_10_kw_when_on(name):
    """Over a grid of speeds, pedals, SOC and machine limits, whenever the engine is asked on its
    torque at the speed it will turn makes at least 10 kW (and no more than WOT)."""
    h = hvsc(name)
    p = h.engine
    on = 0
    for kph, app, bpp, soc, limit in itertools.product((0.0, 3.0, 8.0, 20.0, 45.0, 80.0, 120.0),
                                                       (0.0, 5.0, 20.0, 60.0, 100.0), (0.0, 30.0),
                                                       (5.0, 45.0, 90.0), (0.0, 40.0, 130.0)):
        if app and bpp:
            continue
        out = h.step(0.0, frames(kph, app, bpp, soc, limit))
        cmd = out["HVSC_EngineCmd"]
        if cmd["EngineOnReq"]:
            on += 1
            v = kph / KPH_PER_M_PER_S
            w = max(v / 0.32 * h.gearbox.ratios[h.gear - 1] * h.gearbox.final_drive, h.launch_rad_per_s)
            assert cmd["EngineTorqueReq"] * w >= 10_000.0, (kph, app, bpp, soc, limit)
            assert cmd["EngineTorqueReq"] <= eng.wot_torque_nm(p, w) + 1e-9
    assert on > 20


def test_modes_by_soc_and_demand():
    h = hvsc()
    assert drive(h, 0.5, speed_kph=40.0, app=5.0, soc_pct=80.0)[-1] == pm.ELECTRIC
    assert h.engine_nm == 0.0
    assert drive(h, 0.5, speed_kph=40.0, app=5.0, soc_pct=45.0)[-1] == pm.BSFC_LOAD
    assert drive(h, 0.5, speed_kph=80.0, app=90.0, soc_pct=45.0)[-1] == pm.ENGINE_FIRST
    assert drive(h, 0.5, speed_kph=80.0, app=90.0, soc_pct=80.0)[-1] == pm.MOTOR_FIRST
    out = h.step(0.0, frames(80.0, 90.0, soc_pct=80.0))
    assert out["HVSC_MotorCmd"]["MotorTorqueReq"] == pytest.approx(h.torque_limits_nm[0])  # motor first


def test_soc_low_latches_with_hysteresis():
    h = hvsc()
    c = h.c
    drive(h, 0.1, speed_kph=40.0, app=5.0, soc_pct=100 * c.soc_low - 1)
    assert h.soc_low
    drive(h, 0.1, speed_kph=40.0, app=5.0, soc_pct=100 * 0.5 * (c.soc_low + c.soc_high))
    assert h.soc_low                       # still low inside the band
    drive(h, 0.1, speed_kph=40.0, app=5.0, soc_pct=100 * c.soc_high + 1)
    assert not h.soc_low


def test_min_bsfc_line_is_the_torque_of_peak_efficiency():
    p = catalog.params("pttr-hev").engine
    line = pm.min_bsfc_line(p)
    t_peak = p.bmep_peak_eff_kpa * p.displacement_scaled_l / (4 * np.pi)  # bmep at peak η → torque
    wot = np.array([eng.wot_torque_nm(p, w) for w in line.speed_rad_per_s])
    expected = np.minimum(t_peak, wot)
    assert np.allclose(line.torque_nm, expected, rtol=0.01)
    for w, t in zip(line.speed_rad_per_s[::10], line.torque_nm[::10]):
        assert eng.efficiency(p, t, w) == pytest.approx(max(eng.efficiency(p, x, w)
                                                            for x in np.linspace(1.0, eng.wot_torque_nm(p, w), 50)))


def test_the_demand_threshold_is_per_cycle():
    p = catalog.params("pttr-hev").parallel
    assert pm.DemandThresholds(10.0, 20.0, 30.0).for_cycle("hwfet") == 20_000.0
    assert pm.DemandThresholds(10.0, 20.0, 30.0).for_cycle("my-cycle") == 10_000.0
    assert hvsc(cycle="us06").threshold_w == 1000.0 * p.demand_high_kw.us06


def test_bad_parallel_sections_are_rejected():
    with pytest.raises(ValueError, match="coupling"):
        pm.ParallelControlParams("front", pm.DemandThresholds(1, 1, 1), 0.4, 0.5)
    with pytest.raises(ValueError, match="soc_high"):
        pm.ParallelControlParams("rear_axle", pm.DemandThresholds(1, 1, 1), 0.5, 0.4)


# --- ECMS -------------------------------------------------------------------------------------

def ecms(name: str = "pttr-hev", **ecms_kw) -> EcmsParallelHvsc:
    p = catalog.params(name)
    c = dataclasses.replace(p.parallel, strategy="ecms", ecms=dataclasses.replace(p.parallel.ecms, **ecms_kw))
    return EcmsParallelHvsc(p.hvsc, c, p.brakes, p.glider.mass_kg, p.engine, p.gearbox, p.motor, p.reducer.ratio,
                            p.glider.wheel_radius_m, p.accessory_w, "udds",
                            reducer_drag_nm=p.reducer.loss_torque_fraction * p.motor.torque_max_nm)


def test_the_equivalence_rises_as_the_soc_falls_and_is_never_negative():
    p = pm.EcmsParams(equivalence=3.0, soc_gain=10.0)
    assert equivalence(p, 0.50, 0.50) == 3.0
    assert equivalence(p, 0.40, 0.50) == pytest.approx(4.0)
    assert equivalence(p, 0.95, 0.50) == 0.0


def test_cheap_battery_energy_drives_electrically_and_dear_energy_charges():
    cheap, dear = ecms(equivalence=0.5), ecms(equivalence=8.0)
    drive(cheap, 0.5, speed_kph=50.0, app=10.0)
    assert cheap.mode == pm.ELECTRIC and cheap.engine_nm == 0.0
    drive(dear, 0.5, speed_kph=50.0, app=10.0)
    out = dear.step(0.5, frames(50.0, app=10.0))
    assert dear.mode == pm.BSFC_LOAD and out["HVSC_MotorCmd"]["MotorTorqueReq"] < 0.0  # the engine charges


def test_ecms_meets_the_same_demand_whatever_the_split():
    """Priced as the plant has it: the engine's force after the gearbox's loss, the machine's torque
    with the reducer's drag on top."""
    for h in (ecms(equivalence=0.5), ecms(equivalence=8.0)):
        drive(h, 0.5, speed_kph=50.0, app=10.0)
        s = h.situation(frames(50.0, app=10.0), 10.0)
        out = h.step(0.5, frames(50.0, app=10.0))
        engine, machine = out["HVSC_EngineCmd"]["EngineTorqueReq"], out["HVSC_MotorCmd"]["MotorTorqueReq"]
        assert h.drag_nm == pytest.approx(0.012 * 130.0)
        front = h.engine_wheel_n(s, engine) if engine > 0.0 else 0.0
        assert front < s.k_e * engine or engine == 0.0                  # the gearbox loses some
        assert front + (machine - h.drag_nm) * s.k_m == pytest.approx(s.demand_n, rel=1e-9)


def test_ecms_never_runs_the_engine_below_10_kw():
    on = 0
    cars = {eq: ecms(equivalence=eq) for eq in (1.0, 3.0, 8.0)}
    for eq, kph, app, soc in itertools.product(cars, (3.0, 20.0, 45.0, 80.0, 120.0),
                                               (5.0, 20.0, 60.0, 100.0), (20.0, 55.0, 90.0)):
        h = cars[eq]
        out = h.step(0.0, frames(kph, app, 0.0, soc))
        cmd = out["HVSC_EngineCmd"]
        if cmd["EngineOnReq"]:
            on += 1
            v = kph / KPH_PER_M_PER_S
            w = max(v / 0.32 * h.gearbox.ratios[h.gear - 1] * h.gearbox.final_drive, h.launch_rad_per_s)
            assert cmd["EngineTorqueReq"] * w >= 10_000.0, (eq, kph, app, soc)
            assert cmd["EngineTorqueReq"] <= eng.wot_torque_nm(h.engine, w) + 1e-9
    assert on > 20


def test_ecms_braking_switches_the_engine_off_at_once_regen_first():
    h = ecms(equivalence=8.0)
    drive(h, 1.0, speed_kph=50.0, app=20.0)
    assert h.engine_nm > 0.0
    out = h.step(1.0, frames(50.0, bpp=20.0))
    assert h.mode == pm.BRAKING and out["HVSC_EngineCmd"]["EngineOnReq"] == 0
    assert out["HVSC_MotorCmd"]["MotorTorqueReq"] < 0.0


def test_ecms_needs_a_machine_that_can_drive_alone():
    p = catalog.params("parallel-bas")
    data = {f.name: getattr(p.parallel, f.name) for f in dataclasses.fields(p.parallel)}
    with pytest.raises(ValueError, match="ecms needs coupling: rear_axle"):
        dataclasses.replace(p.parallel, strategy="ecms")
    with pytest.raises(ValueError, match="strategy: expected one of five_modes, demand_assist, ecms"):
        dataclasses.replace(p.parallel, strategy="optimal")
    assert data["strategy"] == "five_modes"
    with pytest.raises(VehicleFileError, match="equivalence"):
        build(pm.EcmsParams, {"equivalence": -1.0}, "parallel.ecms")


# --- the revised five modes (docs/models.md §11 rev., the study's 3.8 and 9.2-9.3) -----------------

def hvsc_with(name: str = "pttr-hev", cycle: str = "udds", **control) -> ParallelHvsc:
    p = catalog.params(name)
    c = dataclasses.replace(p.parallel, **control)
    return ParallelHvsc(p.hvsc, c, p.brakes, p.glider.mass_kg, p.engine, p.gearbox, p.motor,
                        p.reducer.ratio if p.reducer else None, p.glider.wheel_radius_m, p.accessory_w, cycle)


def app_for_force(h: ParallelHvsc, kph: float, force_n: float, soc_pct: float) -> float:
    """The pedal (%) whose demand is ``force_n`` at the wheels (the summed torque curves; the gear the
    shift logic picks depends on the pedal, so a few fixed-point steps)."""
    app = 50.0
    for _ in range(4):
        app = app * force_n / h.situation(frames(kph, app, soc_pct=soc_pct), app).demand_n
    return app


def test_the_pedal_is_applied_to_the_summed_torque_curves():
    """Figure 3-31: the demand is the pedal × (engine WOT + machine) at the wheels, in every mode."""
    h = hvsc()
    s = h.situation(frames(50.0, 40.0), 40.0)
    assert s.demand_n == pytest.approx(0.4 * (s.k_e * s.engine_wot_nm + s.k_m * s.motor_propel_nm))
    assert s.k_e * s.engine_wot_nm > 0.0 and s.k_m * s.motor_propel_nm > 0.0


def test_mode_2_runs_the_engine_on_its_line_and_the_machine_makes_up_the_demand():
    h = hvsc_with(demand_high_kw=pm.DemandThresholds(1000.0, 1000.0, 1000.0))
    drive(h, 0.5, speed_kph=50.0, app=8.0, soc_pct=45.0)
    out = h.step(0.5, frames(50.0, 8.0, soc_pct=45.0))
    s = h.situation(frames(50.0, 8.0, soc_pct=45.0), 8.0)
    assert h.mode == pm.BSFC_LOAD and h.engine_nm == pytest.approx(s.bsfc_nm)
    machine = out["HVSC_MotorCmd"]["MotorTorqueReq"]
    assert s.k_e * h.engine_nm + s.k_m * machine == pytest.approx(s.demand_n, rel=1e-9)


def test_high_demand_where_the_engine_on_its_line_and_the_machine_fall_short():
    """SOC low, the threshold out of reach: mode 2 while the line + the machine can meet the demand,
    mode 3 (the engine first, beyond its line) as soon as they cannot."""
    h = hvsc_with(demand_high_kw=pm.DemandThresholds(1000.0, 1000.0, 1000.0))
    s = h.situation(frames(50.0, 100.0, soc_pct=45.0), 100.0)
    line_n = s.k_e * s.bsfc_nm + s.k_m * s.motor_propel_nm
    below, above = (app_for_force(h, 50.0, f * line_n, 45.0) for f in (0.97, 1.03))
    assert drive(h, 0.3, speed_kph=50.0, app=below, soc_pct=45.0)[-1] == pm.BSFC_LOAD
    assert drive(h, 0.3, speed_kph=50.0, app=above, soc_pct=45.0)[-1] == pm.ENGINE_FIRST
    assert h.engine_nm > s.bsfc_nm


def test_high_demand_above_the_cycles_wheel_power_threshold():
    h = hvsc_with(demand_high_kw=pm.DemandThresholds(8.0, 8.0, 8.0))
    v = 50.0 / KPH_PER_M_PER_S
    below, above = (app_for_force(h, 50.0, kw * 1000.0 / v, 80.0) for kw in (7.0, 9.0))
    assert drive(h, 0.3, speed_kph=50.0, app=below, soc_pct=80.0)[-1] == pm.ELECTRIC
    assert drive(h, 0.3, speed_kph=50.0, app=above, soc_pct=80.0)[-1] == pm.MOTOR_FIRST


def test_a_running_engine_stops_only_below_the_threshold_less_the_hysteresis():
    """A demand between the threshold and 1 kW below it keeps a running engine on and leaves a stopped
    one off (without the band a demand at the threshold switched the engine every period on the bus)."""
    h = hvsc_with(demand_high_kw=pm.DemandThresholds(8.0, 8.0, 8.0))
    v = 50.0 / KPH_PER_M_PER_S
    above, inside, below = (app_for_force(h, 50.0, kw * 1000.0 / v, 80.0) for kw in (9.0, 7.5, 6.5))
    assert drive(h, 0.3, speed_kph=50.0, app=inside, soc_pct=80.0)[-1] == pm.ELECTRIC
    assert drive(h, 0.3, speed_kph=50.0, app=above, soc_pct=80.0)[-1] == pm.MOTOR_FIRST
    assert set(drive(h, 0.3, speed_kph=50.0, app=inside, soc_pct=80.0)) == {pm.MOTOR_FIRST}
    assert drive(h, 0.3, speed_kph=50.0, app=below, soc_pct=80.0)[-1] == pm.ELECTRIC
    h = hvsc_with(demand_high_kw=pm.DemandThresholds(8.0, 8.0, 8.0), demand_high_hysteresis_kw=0.0)
    drive(h, 0.3, speed_kph=50.0, app=above, soc_pct=80.0)
    assert drive(h, 0.3, speed_kph=50.0, app=inside, soc_pct=80.0)[-1] == pm.ELECTRIC


def test_mode_4_saturates_the_machine_and_the_engine_takes_only_the_rest():
    """SOC high, demand high: the machine at its limit, the engine the remainder, at its 10 kW floor
    where the remainder is smaller (a low torque, off its line)."""
    h = hvsc()
    for app in (60.0, 100.0):
        drive(h, 0.3, speed_kph=80.0, app=app, soc_pct=80.0)
        out = h.step(0.3, frames(80.0, app, soc_pct=80.0))
        s = h.situation(frames(80.0, app, soc_pct=80.0), app)
        rest = (s.demand_n - s.k_m * s.motor_propel_nm) / s.k_e
        assert h.mode == pm.MOTOR_FIRST
        assert h.engine_nm == pytest.approx(max(rest, s.floor_nm))
        if rest > s.floor_nm:
            assert out["HVSC_MotorCmd"]["MotorTorqueReq"] == pytest.approx(s.motor_propel_nm)
    drive(h, 0.3, speed_kph=80.0, app=50.0, soc_pct=80.0)      # a remainder below the floor
    s = h.situation(frames(80.0, 50.0, soc_pct=80.0), 50.0)
    assert h.mode == pm.MOTOR_FIRST and h.engine_nm == pytest.approx(s.floor_nm)
    assert s.floor_nm < 0.5 * s.bsfc_nm


def test_a_short_brake_leaves_an_engine_that_is_off_off():
    h = hvsc()
    drive(h, 1.0, speed_kph=40.0, app=5.0, soc_pct=80.0)            # mode 1, the engine off
    assert h.mode == pm.ELECTRIC and h.engine_nm == 0.0
    out = None
    for i in range(300):
        out = h.step(1.0 + i * DT, frames(40.0, bpp=20.0, soc_pct=80.0))
        assert out["HVSC_EngineCmd"]["EngineOnReq"] == 0 and h.mode == pm.ELECTRIC


def test_the_hev_has_no_engine_on_timer_the_plug_in_has_30_s():
    """pttr-hev: the engine off as soon as the SOC is high again; pttr-phev: on for 30 s after it started."""
    hev, phev = hvsc(), hvsc("pttr-phev")
    assert hev.c.engine_min_on_s == 0.0 and phev.c.engine_min_on_s == 30.0
    drive(hev, 1.0, speed_kph=40.0, app=5.0, soc_pct=45.0)
    assert hev.engine_nm > 0.0
    drive(hev, 0.02, t0=1.0, speed_kph=40.0, app=5.0, soc_pct=80.0)
    assert hev.engine_nm == 0.0 and hev.mode == pm.ELECTRIC
    low, high = 100 * phev.c.soc_low - 1, 100 * phev.c.soc_high + 1
    drive(phev, 1.0, speed_kph=40.0, app=5.0, soc_pct=low)
    assert phev.engine_nm > 0.0
    modes = drive(phev, 28.9, t0=1.0, speed_kph=40.0, app=5.0, soc_pct=high)   # started at t = 0
    assert set(modes) == {pm.BSFC_LOAD} and phev.engine_nm > 0.0
    drive(phev, 0.2, t0=29.9, speed_kph=40.0, app=5.0, soc_pct=high)
    assert phev.engine_nm == 0.0 and phev.mode == pm.ELECTRIC


def test_the_timer_holds_only_an_engine_started_for_charging():
    """pttr-phev, SOC high: an engine a full-pedal demand started (mode 4) stops with that demand."""
    h = hvsc("pttr-phev")
    high = 100 * h.c.soc_high + 10
    assert drive(h, 0.3, speed_kph=80.0, app=100.0, soc_pct=high)[-1] == pm.MOTOR_FIRST and h.engine_nm > 0.0
    drive(h, 0.02, t0=0.3, speed_kph=80.0, app=10.0, soc_pct=high)
    assert h.mode == pm.ELECTRIC and h.engine_nm == 0.0


def test_the_plug_in_has_no_high_demand_threshold():
    """pttr-phev: the engine on its minimum-BSFC line (SOC low) or off (SOC high) at any demand its
    machine (with the line) can meet, whatever the wheel power; both sources only beyond that."""
    h = hvsc_with("pttr-phev", cycle="us06", demand_high_kw=pm.DemandThresholds(1.0, 1.0, 1.0))
    assert h.c.high_demand is False
    low, high = 100 * h.c.soc_low - 1, 100 * h.c.soc_high + 1
    for app in (10.0, 30.0, 50.0):
        assert drive(h, 0.3, speed_kph=80.0, app=app, soc_pct=low)[-1] == pm.BSFC_LOAD
        s = h.situation(frames(80.0, app, soc_pct=low), app)
        assert s.demand_n * s.speed_m_per_s > 5_000.0   # far above the (ignored) 1 kW threshold
        assert h.engine_nm == pytest.approx(pm.split_nm(pm.BSFC_LOAD, s)[0])  # mode 2 split
    h = hvsc_with("pttr-phev", cycle="us06", demand_high_kw=pm.DemandThresholds(1.0, 1.0, 1.0))
    for app in (10.0, 30.0):
        assert drive(h, 0.3, speed_kph=80.0, app=app, soc_pct=high)[-1] == pm.ELECTRIC and h.engine_nm == 0.0
    assert drive(h, 0.3, speed_kph=80.0, app=100.0, soc_pct=high)[-1] == pm.MOTOR_FIRST  # a full-pedal launch


def test_demand_assist_is_the_rule_before_the_revision():
    """``strategy: demand_assist``: high above the machine's peak power (not the file's per-cycle
    threshold), no engine-on timer, and a high-demand state for every car."""
    h = hvsc_with("pttr-phev", strategy="demand_assist")
    assert h.threshold_w == 100_000.0 and h.engine_min_on_s == 0.0
    assert drive(h, 0.3, speed_kph=20.0, app=100.0, soc_pct=80.0)[-1] == pm.MOTOR_FIRST
