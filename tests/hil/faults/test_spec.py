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


@pytest.mark.parametrize("rate", ["1e9", "21277.5", "0", "-5", "nan", "inf"])
def test_a_babble_rate_no_bus_carries_is_refused(network, rate):
    """1e9 frames/s made a run take half an hour; a 1 Mbit/s bus carries at most 1e6/47 (its shortest frames)."""
    with pytest.raises(FaultSpecError) as err:
        parse_fault(f"babble:VDS@1s,rate={rate}", network)
    assert str(err.value).startswith(f"fault 'babble:VDS@1s,rate={rate}': rate={float(rate):g}: expected flood "
                                     "frames per second above 0 and at most 21277 (a 1 Mbit/s bus")


def test_the_fastest_babble_is_a_1_mbit_bus_of_its_shortest_frames(network):
    from hil.buses.wire_timing import MAX_BITRATE_BPS, frame_bits
    from hil.faults.kinds.node import BABBLE_RATE_MAX_PER_S
    assert MAX_BITRATE_BPS == 1_000_000 and frame_bits(0, False, stuffing="none") == 47
    assert BABBLE_RATE_MAX_PER_S == pytest.approx(1e6 / 47)
    assert parse_fault(f"babble:VDS@1s,rate={BABBLE_RATE_MAX_PER_S!r}", network).options["rate"] == BABBLE_RATE_MAX_PER_S


def test_a_spec_built_by_hand_is_checked_too(network):
    with pytest.raises(FaultSpecError, match="unknown fault kind 'dup'"):
        check_fault(FaultSpec("dup", "ECM_Status", 1.0), network)
    assert str(FaultSpec("delay", "ECM_Status", 1.0, 0.5, {"by": 0.05})) == "delay:ECM_Status@1s+0.5s,by=0.05"


def test_the_shipped_kinds_in_their_order():
    assert list(REGISTRY) == ["drop", "delay", "duplicate", "corrupt", "freeze", "stuck", "range", "babble", "busoff"]
