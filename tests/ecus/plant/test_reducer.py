"""The single-speed reduction gear: constant drag against the power flow, booked where the torque acts."""

import pytest

from ecus.plant.reducer import ReducerEcu, ReducerParams, machine_torque_nm, wheel_torque_nm


def test_drag_opposes_the_power_flow_and_never_flips_the_sign():
    assert wheel_torque_nm(100.0, 3.72, 7.05) == pytest.approx((100.0 - 3.72) * 7.05)
    assert wheel_torque_nm(2.0, 3.72, 7.05) == 0.0                         # propelling: at most to zero
    assert wheel_torque_nm(-100.0, 3.72, 7.05) == pytest.approx(-103.72 * 7.05)  # regen: wheels supply the drag
    assert wheel_torque_nm(0.0, 3.72, 7.05) == 0.0                         # nothing carried: coasts


def test_tcm_reports_wheel_torque_and_books_input_minus_output_as_loss():
    ecu = ReducerEcu(ReducerParams(), machine_torque_max_nm=310.0, wheel_radius_m=0.32, book_where_acting=False)
    assert ecu.drag_nm == pytest.approx(0.012 * 310)
    rx = {"MCU_Status": {"MotorTorque": 100.0}, "VDS_Status": {"VehicleSpeed": 36.0}}
    out = ecu.step(0.0, rx)["TCM_Status"]
    wheel = 10.0 / 0.32
    assert out["OutputTorque"] == pytest.approx((100 - 3.72) * 7.05)
    assert out["InputSpeed"] == pytest.approx(wheel * 7.05 * 60 / (2 * 3.141592653589793))
    s = ecu.state
    assert s.input_j - s.output_j == pytest.approx(3.72 * wheel * 7.05 * 0.01)


def test_tcm_books_the_torque_of_one_tick_ago_at_the_latest_step_speed():
    # the torque of tick 0 drives body step 0 (VDS after TCM in the period); tick 1 sees that step's speed
    ecu = ReducerEcu(ReducerParams(), 310.0, 0.32)
    for k, torque in enumerate((100.0, 0.0, 0.0)):
        ecu.step(0.01 * k, {"MCU_Status": {"MotorTorque": torque}, "VDS_Status": {"VehicleSpeed": 36.0 + k}})
    mean_wheel = 0.5 * (36.0 + 37.0) / 3.6 / 0.32
    assert ecu.state.input_j == pytest.approx(100.0 * mean_wheel * 7.05 * 0.01)


def test_bad_ratio():
    with pytest.raises(ValueError, match="ratio: expected a value > 0"):
        ReducerParams(ratio=0.0)


def test_machine_torque_is_the_inverse_of_the_wheel_torque():
    drag, ratio = 1.56, 7.05
    for wheel in (500.0, 20.0, -20.0 - drag * ratio, -900.0):
        assert wheel_torque_nm(machine_torque_nm(wheel, drag, ratio), drag, ratio) == pytest.approx(wheel)
    assert machine_torque_nm(-0.5 * drag * ratio, drag, ratio) == 0.0  # within the drag: no machine torque
    assert machine_torque_nm(0.0, drag, ratio) == 0.0
