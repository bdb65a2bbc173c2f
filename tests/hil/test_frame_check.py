"""hil.frame_check: the one receiver check (length, CRC, alive counter, freshness) every receiver uses."""

from __future__ import annotations

import pytest

from hil.frame_check import (CRC_ERROR, LENGTH_ERROR, READABLE, STALE, STATUS_FIELDS, FrameChecker, MessageCheck,
                             silent)
from hil.network import Network


def _data(network, counter, speed=42.0, corrupt=False):
    data = bytearray(network.message("VDS_Status").codec.encode({"VehicleSpeed": speed}, counter))
    if corrupt:
        data[1] ^= 0x10
    return bytes(data)


@pytest.fixture
def check(network):
    return MessageCheck(network.message("VDS_Status"))


def test_first_and_following_counters_are_accepted_without_a_gap(check, network):
    for k in range(40):
        out = {}
        assert check.check(_data(network, k % 16, speed=float(k)), out) == 0
        assert out["VehicleSpeed"] == pytest.approx(k) and check.counter == k % 16
    assert check.status["accepted"] == 40 and check.status["counter_gaps"] == 0


def test_a_jump_is_accepted_with_the_frames_missing(check, network):
    assert check.check(_data(network, 14), {}) == 0
    assert check.check(_data(network, 2), {}) == 3  # 15, 0, 1 missing
    assert check.status["counter_gaps"] == 3 and check.status["accepted"] == 2


def test_a_repeat_is_stale_and_readable(check, network):
    check.check(_data(network, 5), {})
    out = {}
    assert check.check(_data(network, 5, speed=20.0), out) == STALE >= READABLE
    assert out["VehicleSpeed"] == pytest.approx(20.0)  # the values are intact, the receiver decides
    assert check.status["stale_counter"] == 1 and check.status["accepted"] == 1
    assert check.check(_data(network, 6), {}) == 0


def test_a_bad_crc_or_length_is_rejected_and_keeps_the_counter(check, network):
    check.check(_data(network, 0), {})
    assert check.check(_data(network, 1, corrupt=True), {}) == CRC_ERROR < READABLE
    assert check.check(_data(network, 2)[:7], {}) == LENGTH_ERROR < READABLE
    assert check.counter == 0
    assert check.check(_data(network, 2), {}) == 1  # the corrupted frame counts as missing
    s = check.status
    assert (s["crc_errors"], s["length_errors"], s["accepted"], s["counter_gaps"]) == (1, 1, 2, 1)


def test_a_message_without_a_counter_is_never_stale(fixtures_dir):
    plain = Network.from_file(fixtures_dir / "big_endian_e2e.dbc").message("LE_Plain")
    check = MessageCheck(plain)
    data = plain.codec.encode({}, 0)
    assert [check.check(data, {}) for _ in range(3)] == [0, 0, 0]


def test_status_carries_the_contract_fields_and_freshness(network):
    checker = FrameChecker(network, ["VDS_Status", "DRIVER_Pedals"])
    vds = checker.by_name["VDS_Status"]
    assert set(vds.status) == set(STATUS_FIELDS) and vds.status["cycle_s"] == pytest.approx(0.01)
    vds.check(_data(network, 0), {})
    checker.stamp(0.5)
    checker.stamp(0.6)  # nothing new since
    assert vds.status["last_s"] == 0.5 and checker.by_name["DRIVER_Pedals"].status["last_s"] == 0.0
    assert checker.total("accepted") == 1


def test_silent_after_the_cycles():
    assert not silent(1.0, 1.029, 10.0, 3.0) and silent(1.0, 1.0301, 10.0, 3.0)
    assert not silent(None, 5.0, 10.0, 3.0) and not silent(1.0, 5.0, None, 3.0)
