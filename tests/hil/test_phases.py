"""hil.phases: node phases from GenMsgStartDelayTime, computed where no message carries it."""

from __future__ import annotations

import re

import pytest

from hil.errors import DbcError
from hil.network import Network

MS = 1_000_000
ATTR = 'BA_ "GenMsgStartDelayTime" BO_'


def _variant(dbc_path, tmp_path, edit):
    """The project DBC with ``edit(text)`` applied, as a Network."""
    path = tmp_path / "variant.dbc"
    path.write_text(edit(dbc_path.read_text()))
    return path


def _set_delay(frame_id: int, value: str):
    return lambda text: re.sub(rf'^{ATTR} {frame_id} \S+;$', f"{ATTR} {frame_id} {value};", text, flags=re.M)


def test_the_project_dbc_gives_the_designed_phases(network):
    assert network.phases == {"BENCH": 0, "HVSC": 0, "ECM": 2 * MS, "MCU": 2 * MS, "GCU": 2 * MS,
                              "TCM": 4 * MS, "BMS": 4 * MS, "VDS": 6 * MS, "DRIVER": 8 * MS}


def test_without_the_attribute_phases_are_computed_from_the_graph(dbc_path, tmp_path):
    path = _variant(dbc_path, tmp_path, lambda t: re.sub(rf"^{ATTR} .*\n", "", t, flags=re.M))
    # HVSC and DRIVER start the loop (edges into them are feedback); then the longest chain of edges
    # down the node list: ECM <- HVSC; MCU, GCU <- ECM; BMS <- MCU; TCM <- MCU; VDS <- TCM; BENCH <- VDS
    assert Network.from_file(path).phases == {"DRIVER": 0, "HVSC": 0, "ECM": 1 * MS, "MCU": 2 * MS,
                                              "GCU": 2 * MS, "BMS": 3 * MS, "TCM": 3 * MS, "VDS": 4 * MS,
                                              "BENCH": 5 * MS}


def test_a_node_with_the_attribute_on_none_of_its_messages_comes_after_what_it_reads(dbc_path, tmp_path):
    path = _variant(dbc_path, tmp_path, lambda t: re.sub(rf"^{ATTR} (528|529) .*\n", "", t, flags=re.M))
    phases = Network.from_file(path).phases
    # BMS: 1 ms after the latest of what it reads down the node list (HVSC 0 ms; MCU, GCU 2 ms)
    assert phases["BMS"] == 3 * MS and phases["TCM"] == 4 * MS and phases["VDS"] == 6 * MS


def test_a_computed_phase_not_below_the_cycle_time_is_a_dbc_error(dbc_path, tmp_path):
    # DRIVER at 9 ms, and TCM without its own delays
    path = _variant(dbc_path, tmp_path, lambda t: re.sub(rf"^{ATTR} 192 .*\n", "", _set_delay(576, "9")(_set_delay(128, "9")(t)),
                                                         flags=re.M))
    # TCM reads DRIVER_Pedals (DRIVER at 9 ms): computed 10 ms, not below its 10 ms cycle time
    with pytest.raises(DbcError, match="node TCM's computed phase 10 ms .* TCM_Status's cycle time 10 ms"):
        Network.from_file(path)


@pytest.mark.parametrize("frame_id,value,fragments", [
    (160, "10", ["HVSC_MotorCmd", "GenMsgStartDelayTime 10 ms", "10 ms (its cycle time"]),
    (528, "100", ["BMS_Status", "100 ms"]),
    (161, "3", ["HVSC_EngineCmd", "3 ms", "HVSC_MotorCmd", "node HVSC", "0 ms"]),
])
def test_bad_or_inconsistent_delays_are_dbc_errors_naming_the_message(dbc_path, tmp_path, frame_id, value,
                                                                       fragments):
    path = _variant(dbc_path, tmp_path, _set_delay(frame_id, value))
    with pytest.raises(DbcError) as info:
        Network.from_file(path)
    for f in fragments:
        assert f in str(info.value)


def test_a_negative_delay_is_a_dbc_error(dbc_path, tmp_path):
    path = _variant(dbc_path, tmp_path, _set_delay(176, "-1"))
    with pytest.raises(DbcError, match="ECM_Status has GenMsgStartDelayTime -1 ms, outside 0 .. 10 ms"):
        Network.from_file(path)


def test_a_node_that_gives_some_messages_a_delay_and_not_others_is_a_dbc_error(dbc_path, tmp_path):
    path = _variant(dbc_path, tmp_path, lambda t: re.sub(rf"^{ATTR} 177 .*\n", "", t, flags=re.M))
    with pytest.raises(DbcError, match="ECM_Limits has GenMsgStartDelayTime none, but ECM_Status .* has 2 ms"):
        Network.from_file(path)


def test_a_phase_not_below_the_node_period_is_a_dbc_error(network):
    from hil.ecu import TxSchedule

    class FastDriver:  # DRIVER's phase is 8 ms; at a 5 ms period that is no phase
        node, period_s, rx = "DRIVER", 0.005, {}
        tx = {"DRIVER_Pedals": ("AccelPedalPos",)}

    with pytest.raises(DbcError, match="node DRIVER's phase 8 ms is not below its period 5 ms"):
        TxSchedule(FastDriver(), network, 5 * MS)
