"""Faults of a run in processes: which process injects each spec, and the report merged from theirs."""

import can
import pytest

from hil.cycles import load_cycle
from hil.faults import FaultSpecError, parse_fault
from hil.runtime.processes import ProcessFaults, faults_at
from hil.vehicles import load_vehicle


@pytest.fixture(scope="module")
def ecus():
    return list(load_vehicle("conv-100kw").build_ecus(load_cycle("udds")))


def specs(network, *texts):
    return [parse_fault(t, network) for t in texts]


def test_each_spec_goes_to_the_endpoints_it_acts_at(network):
    nodes = ["DRIVER", "HVSC", "ECM", "BENCH"]
    routes = faults_at(specs(network, "drop:ECM_Status@1s", "busoff:HVSC@2s", "babble:ECM@3s",
                             "stuck:DRIVER_Pedals.AccelPedalPos@4s", "corrupt:BENCH_Control@5s"), network, nodes)
    assert routes == {"DRIVER": [2, 3], "HVSC": [1, 2], "ECM": [0, 2], "BENCH": [2, 4]}


def test_a_spec_whose_sender_runs_elsewhere_is_an_error(network):
    with pytest.raises(FaultSpecError, match=r"fault 'drop:HVSC_EngineCmd@1s': acts at HVSC, which this run "
                                             r"does not host \(it hosts ECM\)"):
        faults_at(specs(network, "drop:HVSC_EngineCmd@1s"), network, ["ECM"])


def test_a_node_fault_on_an_outside_node_is_an_error(network, ecus):
    with pytest.raises(FaultSpecError, match="HVSC runs outside the bench"):
        ProcessFaults(network, specs(network, "babble:HVSC@1s"), ecus, ["HVSC"], 10.0)
    with pytest.raises(FaultSpecError, match="acts at HVSC"):
        ProcessFaults(network, specs(network, "drop:HVSC_EngineCmd@1s"), ecus, ["HVSC"], 10.0)
    with pytest.raises(FaultSpecError, match="starts at 12 s, but the run ends at 10 s"):
        ProcessFaults(network, specs(network, "drop:ECM_Status@12s"), ecus, [], 10.0)


def test_each_child_gets_its_specs(network, ecus):
    session = ProcessFaults(network, specs(network, "drop:ECM_Status@1s+1s", "babble:VDS@2s,id=0x10"), ecus, [], 10)
    assert session.child_faults("ECM") == ("drop:ECM_Status@1s+1s", "babble:VDS@2s,id=0x10")
    assert session.child_faults("DRIVER") == ("babble:VDS@2s,id=0x10",)
    assert session.child_faults("TCM") == ("babble:VDS@2s,id=0x10",)
    assert [str(s) for s in session.bench.specs] == ["babble:VDS@2s,id=0x10"]


def test_the_report_sums_the_processes_counts_and_takes_the_duts_changes(network, ecus):
    session = ProcessFaults(network, specs(network, "drop:ECM_Status@1s+1s", "babble:VDS@5s+1s"), ecus, [], 10)
    parent = {"nodes": ["BENCH"], "faults_affected": [10]}
    reports = [{"nodes": ["ECM"], "faults_affected": [100, 7], "status_changes": []},
               {"nodes": ["HVSC"], "faults_affected": [3], "status_changes": [[1.03, 3, 0x1003], [2.21, 1, 0]]},
               {"nodes": ["VDS"], "faults_affected": [150], "status_changes": []}]
    drop, babble = session.report(parent, reports)
    assert drop["frames_affected"] == 100 and babble["frames_affected"] == 10 + 7 + 3 + 150
    assert drop["detected_ms"] == pytest.approx(30.0) and drop["diag"] == "timeout ECM_Status"
    assert drop["state"] == "SafeState" and drop["recovered_s"] == pytest.approx(2.21)
    assert babble["detected_ms"] is None


def test_an_outside_dut_is_seen_on_the_bus(network, ecus):
    session = ProcessFaults(network, specs(network, "drop:ECM_Status@1s+1s"), ecus, ["HVSC"], 10)
    assert session.observer.status_from_bus
    status = network.message("HVSC_Status")
    for t, state, diag, counter in ((0.9, 1, 0, 0), (1.1, 3, 0x1003, 1), (1.2, 3, 0x1003, 2), (2.3, 1, 0, 3)):
        data = status.codec.encode({**status.start_values, "HvscState": state, "DiagCode": diag}, counter)
        session.observer(can.Message(timestamp=t, arbitration_id=status.frame_id, data=data, is_extended_id=False))
    [drop] = session.report({"nodes": ["BENCH"]}, [{"nodes": ["ECM"], "faults_affected": [100],
                                                   "status_changes": [[1.03, 3, 0x1003]]}])
    assert drop["detected_ms"] == pytest.approx(100.0) and drop["reported_ms"] == pytest.approx(100.0)
    assert drop["recovered_s"] == pytest.approx(2.3)
