"""The belted gearbox: the plain gearbox's step with the machine's torque (× belt ratio) at its input."""

import pytest

from ecus.plant.gearbox import GearboxEcu
from ecus.plant.two_axle import BeltedGearboxEcu
from ecus.units import KPH_PER_M_PER_S, RPM_PER_RAD_PER_S
from ecus.vehicles import catalog

BELT = 2.5


def _rx(engine_rpm: float, engine_nm: float, machine_nm: float, speed_m_per_s: float) -> dict:
    return {"ECM_Status": {"EngineSpeed": engine_rpm, "EngineTorque": engine_nm},
            "MCU_Status": {"MotorTorque": machine_nm},
            "VDS_Status": {"VehicleSpeed": speed_m_per_s * KPH_PER_M_PER_S},
            "DRIVER_Pedals": {"AccelPedalPos": 30.0}}


@pytest.fixture
def boxes():
    p = catalog.params("parallel-bas")
    e, r = p.engine, p.glider.wheel_radius_m
    args = (p.gearbox, r, e.idle_rad_per_s, e.redline_rad_per_s, "udds")
    return GearboxEcu(*args), BeltedGearboxEcu(*args, BELT)


@pytest.mark.parametrize("speed_m_per_s", [0.0, 1.0, 12.0])
def test_belt_torque_joins_the_engines_at_the_input(boxes, speed_m_per_s):
    plain, belted = boxes
    rpm = max(speed_m_per_s / plain.r * 14.0 * RPM_PER_RAD_PER_S, 900.0)
    belted.step(0.0, _rx(rpm, 100.0, 20.0, speed_m_per_s))
    plain.step(0.0, _rx(rpm, 100.0 + BELT * 20.0, 0.0, speed_m_per_s))
    assert belted.state == plain.state and belted.state.output_torque_nm > 0.0


@pytest.mark.parametrize("speed_m_per_s", [0.0, 5.0])
def test_engine_off_the_machines_torque_does_not_reach_the_wheels(boxes, speed_m_per_s):
    plain, belted = boxes
    out = dict(belted.step(0.0, _rx(0.0, 0.0, 40.0, speed_m_per_s))["TCM_Status"])
    assert out["OutputTorque"] == 0.0 and belted.state.input_j == 0.0
    assert plain.step(0.0, _rx(0.0, 0.0, 0.0, speed_m_per_s))["TCM_Status"] == out
