"""hil.faults.spec: the grammar reads every kind, alias and option from the registry."""

from __future__ import annotations

import pytest

from hil.faults import REGISTRY, FaultSpec, FaultSpecError, check_fault, parse_fault


def test_aliases_parse_to_the_kind(network):
    assert [parse_fault(s, network).kind for s in ("dup:ECM_Limits@1s", "crc:DRIVER_Pedals@1s",
            "out_of_range:DRIVER_Pedals.AccelPedalPos@1s", "bus_off:ECM@1s")] == \
        ["duplicate", "corrupt", "range", "busoff"]


def test_options_are_parsed_by_their_kind(network):
    assert parse_fault("delay:ECM_Status@2s+1s,by=50ms", network).options == {"by": 0.05}
    assert parse_fault("babble:VDS@1s,id=0x10,rate=500", network).options == {"id": 16.0, "rate": 500.0}
    assert parse_fault("stuck:ECM_Status.EngineTorque@1s,value=150", network).options == {"value": 150.0}


def test_target_parts_follow_the_kinds_target(network):
    spec = parse_fault("stuck:ECM_Status.EngineTorque@1s+250ms", network)
    assert (spec.message, spec.signal, spec.end_s) == ("ECM_Status", "EngineTorque", 1.25)
    node = parse_fault("busoff:ECM@1s", network)
    assert (node.message, node.signal, node.end_s) == (None, None, None)


@pytest.mark.parametrize("text,expected", [
    ("explode:ECM_Status@3s", "unknown fault kind 'explode' (expected one of drop, delay, duplicate, corrupt, "
                              "freeze, stuck, range, babble, busoff)"),
    ("stuck:ECM_Status@1s,rate=3", "unknown option 'rate=3' for stuck (options: value)"),
    ("babble:VDS@1s,id=zz", "id='zz' is not a number"),
    ("delay:ECM_Status@1s,by=soon", "by 'soon' is not a time"),
    ("drop:ECM_Status.EngineTorque@1s", "drop takes a message, not a signal"),
    ("busoff:ECM_Status@1s", "unknown node 'ECM_Status'"),
])
def test_errors_name_the_spec_and_what_was_expected(network, text, expected):
    with pytest.raises(FaultSpecError, match=f"^fault '{text}': ") as err:
        parse_fault(text, network)
    assert expected in str(err.value)


def test_a_spec_built_by_hand_is_checked_too(network):
    with pytest.raises(FaultSpecError, match="unknown fault kind 'dup'"):
        check_fault(FaultSpec("dup", "ECM_Status", 1.0), network)
    assert str(FaultSpec("delay", "ECM_Status", 1.0, 0.5, {"by": 0.05})) == "delay:ECM_Status@1s+0.5s,by=0.05"


def test_the_shipped_kinds_in_their_order():
    assert list(REGISTRY) == ["drop", "delay", "duplicate", "corrupt", "freeze", "stuck", "range", "babble", "busoff"]
