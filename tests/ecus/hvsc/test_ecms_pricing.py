"""The ECMS HVSC prices its candidates all at once (``EcmsParallelHvsc.price``, the plant's many-torque
functions); these tests hold it to pricing them one by one with the plant's scalar models (the code it
replaced, kept here as the reference): the same candidate on every tick, the same floats."""

from __future__ import annotations

import dataclasses
import random

import numpy as np
import pytest

from ecus.hvsc import parallel_modes as pm
from ecus.hvsc.parallel_ecms import EcmsParallelHvsc, cheapest, engine_torques_nm, equivalence
from ecus.plant import driveline as dl
from ecus.plant import engine as eng
from ecus.plant import motor as mot
from ecus.plant.gearbox import wheel_torque_nm, wheel_torques_nm
from ecus.units import KPH_PER_M_PER_S, RPM_PER_RAD_PER_S
from ecus.vehicles import catalog

ENGINE_CARS = ("pttr-hev", "pttr-phev", "pttr-phev-b20", "conv-100kw", "conv-100kw-pl", "diesel-78kw")


def propel_one_by_one(h: EcmsParallelHvsc, s: pm.Situation) -> tuple[int, float, float]:
    """The scalar reference: each candidate priced with the scalar models, the first of least cost."""
    if s.demand_n <= 0.0:
        return pm.ELECTRIC, 0.0, 0.0
    price = equivalence(h.c.ecms, h.soc, h.c.soc_low)
    omega_m = s.speed_m_per_s * h.n_per_nm
    best = None
    for engine in engine_torques_nm(s, h.c.ecms.torques):
        machine = h.machine_nm(s, s.demand_n - (h.engine_wheel_n(s, engine) if engine > 0.0 else 0.0))
        if not -s.motor_regen_nm <= machine <= s.motor_propel_nm:
            continue
        fuel = eng.fuel_power_w(h.engine, engine, s.engine_rad_per_s, False) if engine > 0.0 else 0.0
        dc = float(mot.dc_power_w(h.motor, machine, omega_m)) if machine != 0.0 else 0.0
        cost = fuel + price * dc
        if best is None or cost < best[0]:
            best = (cost, engine, machine)
    if best is None:
        mode = pm.ENGINE_FIRST if pm.engine_feasible(s) else pm.ELECTRIC
        return (mode, *pm.split_nm(mode, s))
    _, engine, machine = best
    return (pm.ELECTRIC if engine == 0.0 else (pm.BSFC_LOAD if machine < 0.0 else pm.ENGINE_FIRST)), engine, machine


def ecms_car(name: str, engine: dict | None = None, driveline: dict | None = None) -> EcmsParallelHvsc:
    p = catalog.params(name)
    e = dataclasses.replace(p.engine, **(engine or {}))
    g = dataclasses.replace(p.gearbox, driveline=dataclasses.replace(p.gearbox.driveline, **(driveline or {})))
    c = dataclasses.replace(p.parallel, strategy="ecms")
    return EcmsParallelHvsc(p.hvsc, c, p.brakes, p.glider.mass_kg, e, g, p.motor, p.reducer.ratio,
                            p.glider.wheel_radius_m, p.accessory_w, "udds",
                            reducer_drag_nm=p.reducer.drag_nm(p.motor.torque_max_nm))


def frames(speed_kph: float, app: float, soc_pct: float, r: float, ratio: float) -> dict:
    return {"DRIVER_Pedals": {"AccelPedalPos": app, "BrakePedalPos": 0.0},
            "MCU_Limits": {"MotorTorqueMaxPropel": 130.0, "MotorTorqueMaxRegen": 130.0},
            "MCU_Status": {"MotorSpeed": speed_kph / KPH_PER_M_PER_S / r * ratio * RPM_PER_RAD_PER_S},
            "BMS_Limits": {"DischargePowerLimit": 32.0, "ChargePowerLimit": 32.0},
            "VDS_Status": {"VehicleSpeed": speed_kph}, "BMS_Status": {"SOC": soc_pct},
            "ECM_Status": {"EngineTorque": 0.0, "EngineSpeed": 0.0}}


VARIANTS = [("pttr-hev", None, None), ("pttr-phev", None, None),
            ("pttr-hev", {"calibration": "e10_si"}, None),                 # the full-load derate
            ("pttr-hev", None, {"model": "power_loss"}),
            ("pttr-hev", None, {"ts_loss_side": "input"})]


@pytest.mark.parametrize("name,engine,driveline", VARIANTS)
def test_priced_at_once_the_same_candidate_as_one_by_one(name, engine, driveline):
    """On 600 made-up ticks (speeds from rest to 130 km/h, any pedal, SOC across the band): the same
    mode, the same engine and machine torques, to the last bit."""
    h = ecms_car(name, engine, driveline)
    rng = random.Random(7)
    chosen = set()
    for i in range(600):
        speed, app, soc = rng.uniform(0.0, 130.0), rng.uniform(0.0, 100.0), rng.uniform(10.0, 90.0)
        rx = frames(speed, app, soc, h.r, h.n_per_nm * h.r)
        h.soc = soc / 100.0
        s = h.situation(rx, app)
        got = h._propel(s, app)
        assert got == propel_one_by_one(h, s), (i, speed, app, soc)
        chosen.add(got[0])
    assert {pm.ELECTRIC, pm.ENGINE_FIRST} <= chosen  # both kinds of candidate won somewhere


def test_the_costs_are_the_scalar_costs():
    h = ecms_car("pttr-phev")
    rx = frames(60.0, 30.0, 45.0, h.r, h.n_per_nm * h.r)
    h.soc = 0.45
    s = h.situation(rx, 30.0)
    engines = engine_torques_nm(s, h.c.ecms.torques)
    costs, machines = h.price(s, engines)
    price = equivalence(h.c.ecms, h.soc, h.c.soc_low)
    for e, m, c in zip(engines, machines, costs):
        assert m == h.machine_nm(s, s.demand_n - (h.engine_wheel_n(s, e) if e > 0.0 else 0.0))
        if c is not None:
            fuel = eng.fuel_power_w(h.engine, e, s.engine_rad_per_s, False) if e > 0.0 else 0.0
            assert c == fuel + price * (float(mot.dc_power_w(h.motor, m, s.speed_m_per_s * h.n_per_nm)) if m else 0.0)


def test_cheapest_is_the_first_of_equal_costs_and_skips_the_infeasible():
    assert cheapest([None, 3.0, 2.0, 2.0, None]) == 2
    assert cheapest([None, None]) is None
    assert cheapest([5.0]) == 0


@pytest.mark.parametrize("name", ENGINE_CARS)
def test_fuel_powers_are_the_scalar_fuel_powers(name):
    p = catalog.params(name).engine
    for cal in (None, *eng.CALIBRATIONS.values()):
        for w in (p.idle_rad_per_s, 250.0, p.redline_rad_per_s):
            torques = [0.0, -5.0, *np.linspace(1.0, eng.wot_torque_nm(p, w), 40).tolist()]
            assert eng.fuel_powers_on_w(p, torques, w, cal) == [eng.fuel_power_w(p, t, w, False, cal) for t in torques]


@pytest.mark.parametrize("name", ENGINE_CARS)
def test_wheel_torques_are_the_scalar_wheel_torques(name):
    g = catalog.params(name).gearbox
    torques = [0.0, -30.0, -0.5, 0.5, *np.linspace(1.0, 300.0, 30).tolist()]
    for d in (g.driveline, dataclasses.replace(g.driveline, model="power_loss"),
              dataclasses.replace(g.driveline, model="torque_speed", ts_loss_side="input")):
        gb = dataclasses.replace(g, driveline=d)
        for gear in range(1, len(g.ratios) + 1):
            for w_e, w_in in ((120.0, 40.0), (200.0, 200.0), (400.0, 400.0)):
                assert wheel_torques_nm(gb, gear, torques, w_e, w_in) == [
                    wheel_torque_nm(gb, gear, t, w_e, w_in) for t in torques]
        assert dl.output_torques_nm(d, torques, 300.0, 9.0) == [dl.output_torque_nm(d, t, 300.0, 9.0) for t in torques]


def test_dc_powers_are_the_scalar_dc_powers():
    m = catalog.params("pttr-phev").motor
    torques = [0.0, -130.0, -1e-3, 1e-3, 65.0, 130.0]
    for w in (0.0, 100.0, 900.0):
        assert mot.dc_powers_w(m, torques, w) == [float(mot.dc_power_w(m, t, w)) if t else 0.0 for t in torques]
