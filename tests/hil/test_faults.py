"""hil.faults on the lockstep channel: what each fault does to the frames; the host's rx status for monitors."""

from __future__ import annotations

import pytest

from hil.ecu import RX_STATUS_FIELDS
from hil.faults import FaultInjector, parse_fault
from hil.runtime.lockstep import LockstepRun

TICK_NS = 10_000_000


class Vds:
    node = "VDS"
    period_s = 0.01
    tx = {"VDS_Status": ("VehicleSpeed",)}
    rx = {}

    def step(self, t_s, rx):
        return {"VDS_Status": {"VehicleSpeed": 100.0 * t_s}}


class Driver:
    """Records what it receives and the status the host keeps for it."""

    node = "DRIVER"
    period_s = 0.01
    tx = {"DRIVER_Pedals": ("AccelPedalPos",)}
    rx = {"VDS_Status": ("VehicleSpeed",)}

    def __init__(self):
        self.seen, self.status = [], None

    def attach_rx_status(self, status):
        self.status = status

    def step(self, t_s, rx):
        self.seen.append((round(t_s, 3), rx["VDS_Status"]["VehicleSpeed"], dict(self.status["VDS_Status"])))
        return {"DRIVER_Pedals": {"AccelPedalPos": 0.0}}


def _run(network, spec=None, ticks=30):
    """Ticks 0..ticks-1 of VDS and the driver on the real lockstep loop, with the fault ``spec`` injected."""
    injector = FaultInjector(network, [parse_fault(spec, network)] if spec else [])
    driver = Driver()
    frames = []
    with LockstepRun(network, [Vds(), driver], faults=injector) as run:
        assert run.tick_ns == TICK_NS
        run.add_listener(frames.append)
        run.run((ticks - 1) * TICK_NS / 1e9)
    return driver, run.hosts[1], injector, frames


def test_the_host_keeps_age_and_e2e_counts_for_a_monitoring_ecu(network):
    driver, host, _, _ = _run(network)
    assert set(driver.status["VDS_Status"]) == set(RX_STATUS_FIELDS)
    # DRIVER (8 ms into each tick) sees the VDS frame of the same tick (sent at 6 ms)
    t, _, status = driver.seen[5]
    assert status["cycle_s"] == 0.01 and status["last_s"] == t == 0.058 and status["accepted"] == 6
    assert driver.seen[0][2]["last_s"] == 0.008 and driver.seen[0][2]["accepted"] == 1


def test_drop_window_ages_the_input(network):
    driver, host, injector, _ = _run(network, "drop:VDS_Status@0.1s+0.05s")
    ages = {t: round(t - s["last_s"], 3) for t, _, s in driver.seen}
    # VDS's frames of 0.106 .. 0.146 s are dropped; DRIVER runs at 0.098, 0.108, ...
    assert ages[0.098] == 0.0 and ages[0.148] == 0.05 and ages[0.158] == 0.0
    assert injector.faults[0].frames_affected == 5 and host.stats.counter_gaps == 5


@pytest.mark.parametrize("spec,field", [("corrupt:VDS_Status@0.1s+0.02s", "crc_errors"),
                                        ("duplicate:VDS_Status@0.1s+0.02s", "stale_counter"),
                                        ("freeze:VDS_Status@0.1s+0.02s", "stale_counter")])
def test_e2e_faults_are_counted_per_message(network, spec, field):
    driver, host, _, _ = _run(network, spec)
    status = driver.status["VDS_Status"]
    assert status[field] == 2 and host.stats.rejected == 2


def test_stuck_and_delay_change_what_arrives(network):
    driver, _, _, _ = _run(network, "stuck:VDS_Status.VehicleSpeed@0.1s+0.05s,value=42")
    seen = dict((t, v) for t, v, _ in driver.seen)
    assert seen[0.108] == pytest.approx(42.0) and seen[0.148] == pytest.approx(42.0)
    assert seen[0.158] == pytest.approx(15.6)  # VDS's speed of 0.156 s, seen 2 ms later
    driver, _, _, frames = _run(network, "delay:VDS_Status@0.1s+0.1s,by=30ms")
    seen = dict((t, v) for t, v, _ in driver.seen)
    assert seen[0.128] == pytest.approx(9.6) and seen[0.138] == pytest.approx(10.6)  # the 0.106 s frame, 30 ms late


def test_babble_floods_and_starves(network):
    _, host, injector, frames = _run(network, "babble:DRIVER@0.1s+0.05s,id=0x10")
    assert sum(f.arbitration_id == 0x10 for f in frames) >= 40
    assert host.stats.counter_gaps == 5 and injector.faults[0].frames_affected == 10  # VDS's and DRIVER's own
