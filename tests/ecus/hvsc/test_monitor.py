"""The HVSC's input monitor as a state machine: Ready → Degraded → SafeState, the debouncing of each
fault class (timeout cycles, E2E errors in a window, plausibility steps) and the recovery after
``heal_s`` of healthy inputs. The monitor is driven directly, with the frame status a host keeps."""

from __future__ import annotations

import pytest

from ecus.hvsc.monitor import (DEGRADED, E2E, LOST_FRAMES, PLAUSIBILITY, RANGE, READY, SAFE_STATE, TIMEOUT,
                               InputMonitor, MonitorParams, diag_name)

PEDALS, ECM = "DRIVER_Pedals", "ECM_Status"   # inputs 1 and 2 (sorted)
CYCLE_S = 0.01
RANGES = {(PEDALS, "AccelPedalPos"): (0.0, 100.0)}


def frame_status(cycle_s: float = CYCLE_S) -> dict[str, float]:
    """One message's receive status as the host keeps it (``hil/ecu.py``)."""
    return {"accepted": 0, "crc_errors": 0, "length_errors": 0, "stale_counter": 0, "counter_gaps": 0,
            "last_s": 0.0, "cycle_s": cycle_s}


class Inputs:
    """A monitor over two messages with frame status, stepped every 10 ms."""

    def __init__(self, **params) -> None:
        self.monitor = InputMonitor(MonitorParams(**params), (ECM, PEDALS), RANGES)
        self.status = {PEDALS: frame_status(), ECM: frame_status()}
        self.monitor.attach(self.status)
        self.rx = {PEDALS: {"AccelPedalPos": 10.0}, ECM: {}}
        self.k = 0

    @property
    def t_s(self) -> float:
        return self.k * CYCLE_S

    def step(self, silent: tuple[str, ...] = (), plausible: dict[str, bool] | None = None) -> int:
        """The next step: every message not ``silent`` arrives (fresh) at it."""
        self.k += 1
        for name, s in self.status.items():
            if name not in silent:
                s["last_s"] = self.t_s
                s["accepted"] += 1
        return self.monitor.check(self.t_s, self.rx, plausible or {})

    def steps(self, n: int, **kwargs) -> list[int]:
        return [self.step(**kwargs) for _ in range(n)]

    @property
    def code(self) -> int:
        return self.monitor.diag_code


def code(cls: int, index: int) -> int:
    return cls << 8 | index


def test_healthy_inputs_stay_ready_with_no_code():
    inputs = Inputs()
    assert inputs.steps(50) == [READY] * 50 and inputs.code == 0


def test_a_timeout_trips_after_timeout_cycles_of_silence():
    inputs = Inputs(timeout_cycles=3.0)
    inputs.steps(5)
    # last frame at 0.05 s: 0.06 and 0.07 are still within 3 cycles, 0.08 is not
    assert inputs.steps(3, silent=(ECM,)) == [READY, READY, SAFE_STATE]
    assert inputs.code == code(TIMEOUT, 2)
    assert inputs.monitor.fresh(PEDALS, inputs.t_s) and not inputs.monitor.fresh(ECM, inputs.t_s)


def test_a_message_without_a_cycle_time_never_times_out():
    inputs = Inputs()
    inputs.status[ECM]["cycle_s"] = 0.0
    assert inputs.steps(20, silent=(ECM,)) == [READY] * 20


def test_one_e2e_error_degrades_and_a_second_within_the_window_goes_to_safe_state():
    inputs = Inputs(e2e_errors=2, timeout_cycles=3.0)
    inputs.step()
    inputs.status[ECM]["crc_errors"] += 1
    assert inputs.step() == DEGRADED and inputs.code == code(E2E, 2)
    assert inputs.step() == DEGRADED  # no new error: no new finding, still latched
    inputs.status[ECM]["stale_counter"] += 1
    assert inputs.step() == SAFE_STATE and inputs.code == code(E2E, 2)


def test_e2e_errors_further_apart_than_the_window_only_degrade():
    inputs = Inputs(e2e_errors=2, timeout_cycles=3.0, heal_s=1.0)
    inputs.step()
    inputs.status[ECM]["length_errors"] += 1
    assert inputs.step() == DEGRADED
    inputs.steps(3)  # the first error leaves the 30 ms window
    inputs.status[ECM]["crc_errors"] += 1
    assert inputs.step() == DEGRADED and inputs.code == code(E2E, 2)


def test_e2e_errors_counted_before_the_monitor_attached_are_not_new():
    monitor = InputMonitor(MonitorParams(), (ECM, PEDALS), RANGES)
    status = {PEDALS: frame_status(), ECM: {**frame_status(), "crc_errors": 5, "counter_gaps": 3}}
    monitor.attach(status)
    for s in status.values():
        s["last_s"] = 0.01
    assert monitor.check(0.01, {PEDALS: {"AccelPedalPos": 10.0}}) == READY


def test_lost_frames_degrade():
    inputs = Inputs()
    inputs.step()
    inputs.status[PEDALS]["counter_gaps"] += 2
    assert inputs.step() == DEGRADED and inputs.code == code(LOST_FRAMES, 1)


@pytest.mark.parametrize("value,state", [(0.0, READY), (100.0, READY), (100.5, SAFE_STATE), (-0.1, SAFE_STATE)])
def test_a_value_outside_its_range_goes_to_safe_state_at_once(value, state):
    inputs = Inputs()
    inputs.rx[PEDALS]["AccelPedalPos"] = value
    assert inputs.step() == state
    assert inputs.code == (code(RANGE, 1) if state == SAFE_STATE else 0)


def test_plausibility_is_debounced_over_plausibility_steps_in_a_row():
    inputs = Inputs(plausibility_steps=3)
    bad, good = {ECM: False}, {ECM: True}
    assert inputs.steps(2, plausible=bad) == [READY, READY]
    assert inputs.step(plausible=good) == READY  # a plausible step restarts the count
    assert inputs.steps(3, plausible=bad) == [READY, READY, SAFE_STATE]
    assert inputs.code == code(PLAUSIBILITY, 2)


def test_recovery_after_heal_s_of_healthy_inputs():
    inputs = Inputs(heal_s=0.05)
    inputs.rx[PEDALS]["AccelPedalPos"] = 120.0
    assert inputs.step() == SAFE_STATE
    inputs.rx[PEDALS]["AccelPedalPos"] = 50.0
    # the last fault at 0.01 s: healthy from 0.02, Ready once 0.05 s have passed since the fault
    assert inputs.steps(5) == [SAFE_STATE] * 4 + [READY]
    assert inputs.code == 0


def test_a_fault_during_healing_restarts_it():
    inputs = Inputs(heal_s=0.05)
    inputs.status[ECM]["counter_gaps"] += 1
    assert inputs.step() == DEGRADED
    inputs.steps(3)
    inputs.status[ECM]["counter_gaps"] += 1
    assert inputs.step() == DEGRADED
    assert inputs.steps(5) == [DEGRADED] * 4 + [READY]


def test_the_state_escalates_but_never_drops_to_a_lesser_fault():
    inputs = Inputs(heal_s=1.0)
    inputs.status[ECM]["counter_gaps"] += 1
    assert inputs.step() == DEGRADED and inputs.code == code(LOST_FRAMES, 2)
    inputs.rx[PEDALS]["AccelPedalPos"] = 101.0
    assert inputs.step() == SAFE_STATE and inputs.code == code(RANGE, 1)
    inputs.rx[PEDALS]["AccelPedalPos"] = 50.0
    inputs.status[ECM]["counter_gaps"] += 1
    assert inputs.step() == SAFE_STATE and inputs.code == code(RANGE, 1)  # a lesser finding keeps the latch


def test_the_code_moves_to_a_remaining_fault_of_the_same_weight_when_the_latched_one_heals():
    inputs = Inputs(heal_s=1.0)
    inputs.rx[PEDALS]["AccelPedalPos"] = 101.0
    assert inputs.step() == SAFE_STATE and inputs.code == code(RANGE, 1)
    inputs.rx[PEDALS]["AccelPedalPos"] = 50.0
    inputs.steps(3, silent=(ECM,))
    assert inputs.monitor.state == SAFE_STATE and inputs.code == code(TIMEOUT, 2)


def test_without_frame_status_only_ranges_and_plausibility_are_checked():
    monitor = InputMonitor(MonitorParams(plausibility_steps=1), (ECM, PEDALS), RANGES)
    rx = {PEDALS: {"AccelPedalPos": 10.0}}
    assert monitor.fresh(ECM, 5.0)  # every input is fresh on the direct path
    assert [monitor.check(t, rx) for t in (1.0, 2.0, 3.0)] == [READY] * 3  # no frames: no timeout
    assert monitor.check(4.0, rx, {ECM: False}) == SAFE_STATE


def test_diag_names_spell_out_the_class_and_the_input():
    rx = (ECM, PEDALS)
    assert diag_name(0, rx) == "none"
    assert diag_name(code(TIMEOUT, 2), rx) == "timeout ECM_Status"
    assert diag_name(code(RANGE, 1), rx) == "range DRIVER_Pedals"
    assert diag_name(code(E2E, 7), rx) == "e2e input 7"
    assert diag_name(0x6000, rx) == "brake_override"


# --- the plausibility helpers of the electrified HVSCs -------------------------------------------

def test_an_echo_is_one_of_the_last_requests_within_the_limits():
    from ecus.hvsc.monitor import Echo
    echo = Echo()
    for torque in (100.0, 120.0, 140.0, 160.0):
        echo.push(torque)
    assert echo.plausible(150.0, 10.0, 0.1)
    assert echo.plausible(185.0, 10.0, 0.1)                   # 160 + 10 + 10 % of 160 = 186 at most
    assert not echo.plausible(190.0, 10.0, 0.1)
    assert echo.plausible(50.0, 10.0, 0.1, hi=50.0)           # the device held to its stated limit
    assert not echo.plausible(-300.0, 10.0, 0.1, lo=-250.0, hi=250.0)


def test_a_soc_jump_is_implausible_until_the_report_comes_back():
    from ecus.hvsc.monitor import SocJump
    jump = SocJump(rate_pct_per_s=1.5)
    assert jump.plausible(0.01, 60.0)                          # the first report is the reference
    assert jump.plausible(0.11, 59.9)                          # 0.1 % in 100 ms: a fast but real pack
    assert [jump.plausible(t, 20.0) for t in (0.21, 0.31, 0.41)] == [False] * 3   # held: still a jump
    assert jump.plausible(0.51, 59.8)                          # the real value again


def test_a_soc_jump_needs_a_first_report():
    from ecus.hvsc.monitor import SocJump
    jump = SocJump(rate_pct_per_s=1.5)
    assert jump.plausible(0.0, 0.0) and jump.ref is None       # 0: no report yet


def test_a_soc_held_between_reports_is_timed_from_its_first_report():
    """The direct path hands the BMS's 100 ms report over every 10 ms tick: the move at the next report
    is 100 ms worth, not 10 ms worth (pttr-phev with a 1 kWh pack went to SafeState 4 s into the HWFET)."""
    from ecus.hvsc.monitor import SocJump
    jump = SocJump(rate_pct_per_s=1.5)
    assert all(jump.plausible(k / 100, 60.0) for k in range(1, 11))   # held for 100 ms
    assert jump.plausible(0.11, 59.88)                                 # 1.2 %/s over the 100 ms
    assert not jump.plausible(0.12, 59.5)                              # 38 %/s


def test_the_soc_rate_bound_comes_from_the_pack():
    from ecus.hvsc.monitor import soc_rate_bound_pct_per_s
    assert soc_rate_bound_pct_per_s(50_000.0, 3100.0) == pytest.approx(2 * 100 * 50 / 3.1 / 3600)  # series-base
    from hil.vehicles import load_vehicle
    small = load_vehicle("pttr-phev", {"battery.energy_kwh": 1.0}).params.hvsc_monitor()
    assert small.soc_rate_max_pct_per_s == pytest.approx(2 * 100 * 114 / 1.0 / 3600)
    assert load_vehicle("conv-100kw").params.hvsc_monitor().soc_rate_max_pct_per_s is None   # no pack
    fixed = load_vehicle("bev", {"monitor.soc_rate_max_pct_per_s": 0.5}).params.hvsc_monitor()
    assert fixed.soc_rate_max_pct_per_s == 0.5


def test_a_draw_asked_under_the_previous_limits_is_plausible():
    """At the edge of the SOC window the discharge limit falls to 0 between two reports; the draw in the
    report was asked under the limit before."""
    from ecus.hvsc.monitor import limits_cover_draw
    p, draw = MonitorParams(), {"PackVoltage": 340.0, "PackCurrent": 56.0}               # 19 kW
    now, before = {"DischargePowerLimit": 0.0, "ChargePowerLimit": 114.0}, {"DischargePowerLimit": 114.0,
                                                                            "ChargePowerLimit": 114.0}
    assert not limits_cover_draw(p, draw, now)
    assert limits_cover_draw(p, draw, now, before)
    assert not limits_cover_draw(p, draw, now, now)


def test_a_charge_the_hvsc_commanded_itself_is_plausible():
    """A genset's power, decided every 100 ms, charging a full pack (charge limit 0) as the motor's draw
    falls: the HVSC's own doing; a charge beyond both is still implausible."""
    from ecus.hvsc.monitor import limits_cover_draw
    p, full = MonitorParams(), {"DischargePowerLimit": 50.0, "ChargePowerLimit": 0.0}
    charging = {"PackVoltage": 300.0, "PackCurrent": -30.0}                               # 9 kW in
    assert not limits_cover_draw(p, charging, full, full)
    assert limits_cover_draw(p, charging, full, full, own_charge_kw=10.0)
    assert not limits_cover_draw(p, {"PackVoltage": 300.0, "PackCurrent": -200.0}, full, full, own_charge_kw=10.0)
    assert not limits_cover_draw(p, {"PackVoltage": 300.0, "PackCurrent": 300.0},
                                 {"DischargePowerLimit": 50.0, "ChargePowerLimit": 0.0}, full, own_charge_kw=90.0)


def test_the_pack_draw_must_fit_the_bms_limits():
    from ecus.hvsc.monitor import limits_cover_draw
    p, limits = MonitorParams(), {"DischargePowerLimit": 100.0, "ChargePowerLimit": 50.0}
    assert limits_cover_draw(p, {"PackVoltage": 400.0, "PackCurrent": 250.0}, limits)      # 100 kW
    assert limits_cover_draw(p, {"PackVoltage": 400.0, "PackCurrent": 285.0}, limits)      # 114 < 115 kW
    assert not limits_cover_draw(p, {"PackVoltage": 400.0, "PackCurrent": 300.0}, limits)  # 120 kW
    assert not limits_cover_draw(p, {"PackVoltage": 400.0, "PackCurrent": -200.0}, limits)  # charging 80 kW


def test_without_frame_status_the_first_step_is_not_a_report():
    monitor = InputMonitor(MonitorParams(), (ECM, PEDALS), RANGES)
    assert not monitor.fresh(ECM, 0.0) and monitor.fresh(ECM, 0.01)


def test_with_frame_status_a_step_at_zero_is_fresh_only_after_a_frame():
    monitor = InputMonitor(MonitorParams(), (ECM, PEDALS), RANGES)
    status = {PEDALS: frame_status(), ECM: frame_status()}
    monitor.attach(status)
    assert not monitor.fresh(ECM, 0.0)
    status[ECM]["accepted"] = 1
    assert monitor.fresh(ECM, 0.0)
