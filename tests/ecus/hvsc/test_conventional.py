"""The conventional HVSC's pedal map: the accelerator scales what the powertrain can deliver now."""

import pytest

from ecus.hvsc.conventional import ConventionalHvsc, TractionLimit
from ecus.plant.gearbox import overall_ratio
from ecus.vehicles import catalog

BOX = catalog.params("conv-100kw").gearbox


def _rx(app: float, gear: int, engine_rpm: float, input_rpm: float, t_max: float) -> dict:
    return {"DRIVER_Pedals": {"AccelPedalPos": app, "BrakePedalPos": 0.0},
            "ECM_Limits": {"EngineTorqueMax": t_max}, "ECM_Status": {"EngineTorque": 0.0, "EngineSpeed": engine_rpm},
            "TCM_Status": {"GearActual": gear, "InputSpeed": input_rpm}}


def test_without_tyres_the_pedal_scales_the_engines_limit():
    hvsc = ConventionalHvsc(catalog.params("conv-100kw").brakes, 1500.0)
    out = hvsc.step(0.0, _rx(50.0, 1, 2000.0, 2000.0, 160.0))
    assert out["HVSC_EngineCmd"]["EngineTorqueReq"] == pytest.approx(80.0)
    assert "TCM_Status" not in hvsc.rx


def test_the_tyres_limit_what_the_pedal_scales_in_low_gear():
    traction = TractionLimit(BOX, wheel_torque_max_nm=2500.0)
    hvsc = ConventionalHvsc(catalog.params("conv-100kw").brakes, 1500.0, traction=traction)
    assert hvsc.rx["TCM_Status"] == ("GearActual", "InputSpeed")
    locked = hvsc.step(0.0, _rx(50.0, 1, 2000.0, 2000.0, 160.0))["HVSC_EngineCmd"]["EngineTorqueReq"]
    assert locked == pytest.approx(0.5 * 2500.0 / overall_ratio(BOX, 1))   # the tyres' 2500 N·m in first
    slipping = hvsc.step(0.01, _rx(100.0, 1, 800.0, 200.0, 160.0))["HVSC_EngineCmd"]["EngineTorqueReq"]
    assert slipping == pytest.approx(2500.0 / (overall_ratio(BOX, 1) * BOX.launch_torque_ratio))
    top = hvsc.step(0.02, _rx(50.0, 6, 2000.0, 2000.0, 160.0))["HVSC_EngineCmd"]["EngineTorqueReq"]
    assert top == pytest.approx(80.0)  # in sixth the engine is the limit
