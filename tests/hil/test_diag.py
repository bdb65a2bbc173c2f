"""``hil.diag.diag_name`` agrees with the HVSC's own ``ecus.hvsc.monitor.diag_name`` on every code."""

from __future__ import annotations

import pytest

from ecus.hvsc.monitor import InputMonitor, diag_name as ecus_diag_name
from hil.cycles import load_cycle, truncate
from hil.diag import NO_PROPULSION_POWER, dbc_inputs, diag_name, vehicle_inputs
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.vehicles import catalogs, load_vehicle
from tests.tool_scripts import load_tool

ALL_CODES = range(0x10000)


@pytest.fixture(scope="module")
def network():
    return Network.from_file(DBC_DEFAULT)


def test_every_code_named_as_the_hvsc_names_it_from_the_dbc(network):
    inputs = dbc_inputs(network)
    assert inputs[:3] == ["BENCH_Control", "BMS_Limits", "BMS_Status"] and "DRIVER_Pedals" in inputs
    differ = [c for c in ALL_CODES if diag_name(network, c) != ecus_diag_name(c, inputs)]
    assert differ == [NO_PROPULSION_POWER]   # the electric HVSC's own code, outside the monitor's scheme
    assert diag_name(network, 0x1003) == "timeout BMS_Status"
    assert diag_name(network, 0x6000) == diag_name(network, 0x6000, []) == "brake_override"


def _vehicles():
    return sorted({name for c in catalogs() for name in c.names()})


def test_every_vehicle_s_hvsc_inputs_name_every_code_as_it_does(network):
    cycle = truncate(load_cycle("udds"), 1.0)
    checked = 0
    for name in _vehicles():
        inputs = vehicle_inputs(load_vehicle(name), cycle)
        if inputs is None:
            continue
        hvsc = next(e for e in load_vehicle(name).build_ecus(cycle) if e.node == "HVSC")
        monitor = getattr(hvsc, "monitor", None)
        if isinstance(monitor, InputMonitor):   # the indices the HVSC puts in its DiagCode
            assert sorted(monitor.index, key=monitor.index.get) == inputs, name
        codes = [(cls << 8) | i for cls in range(0x100) for i in range(len(inputs) + 2)]
        assert [diag_name(network, c, inputs) for c in codes if c != NO_PROPULSION_POWER] == \
               [ecus_diag_name(c, hvsc.rx) for c in codes if c != NO_PROPULSION_POWER], name
        checked += 1
    assert checked >= 3


def test_a_conventional_car_s_codes_need_its_inputs(network):
    inputs = vehicle_inputs(load_vehicle("conv-100kw"), truncate(load_cycle("udds"), 1.0))
    assert inputs == ["DRIVER_Pedals", "ECM_Limits", "ECM_Status", "TCM_Status"]   # with traction control
    assert diag_name(network, 0x1003, inputs) == "timeout ECM_Status"
    assert diag_name(network, 0x2001, inputs) == "e2e DRIVER_Pedals"
    assert diag_name(network, 0x2009, inputs) == "e2e input 9"
    assert diag_name(network, NO_PROPULSION_POWER, inputs) == "no_propulsion_power"
    assert diag_name(network, 0) == "none"


def test_the_diagcode_table_in_the_docs_is_current():
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    module = load_tool("diagcode-table")
    assert (root / "docs" / "diagcodes.md").read_text() == module.table(), \
        "docs/diagcodes.md is stale: .venv/bin/python tools/diagcode-table > docs/diagcodes.md"


def test_fault_reports_name_the_diag_code(hil):
    r = hil("run", "conv-100kw", "--cycle", "udds", "--duration", "30", "--fault", "drop:ECM_Status@25s+1s", "--json")
    assert r.code == 0, r.err
    [fault] = r.json()["faults"]
    assert fault["diag_code"] == 0x1003 and fault["diag"] == "timeout ECM_Status"
    assert fault["diags"] == ["timeout ECM_Status"]
