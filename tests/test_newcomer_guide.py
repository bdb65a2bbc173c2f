"""The README's newcomer's guide, done once each: add an ECU, a vehicle and a bus by touching only the
files the guide lists (a fault kind: tests/hil/faults/test_registry.py)."""

from __future__ import annotations

import can
from can.interfaces.virtual import VirtualBus
import pytest

from ecus.vehicles import DIRECTORY, Catalog
from hil.cycles import Cycle, load_cycle
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.runner import run_lockstep, run_realtime
from hil.study.tables import vehicle_table

# 1. a node and its message in the DBC
DCDC_DBC = """
BO_ 1008 DCDC_Status: 8 DCDC
 SG_ OutputVoltage : 0|16@1+ (0.01,0) [0|655.35] "V" HVSC
 SG_ DcdcStatusCounter : 48|4@1+ (1,0) [0|15] "" HVSC
 SG_ DcdcStatusCRC : 56|8@1+ (1,0) [0|255] "" HVSC
"""


class DcdcEcu:
    """2. The ECU: a DBC node, its period, what it sends and reads, and one step in physical values."""

    node, period_s = "DCDC", 0.1
    tx = {"DCDC_Status": ("OutputVoltage",)}
    rx = {"VDS_Status": ("VehicleSpeed",)}

    def step(self, t_s: float, rx):
        moving = rx["VDS_Status"]["VehicleSpeed"] > 1.0
        return {"DCDC_Status": {"OutputVoltage": 14.2 if moving else 13.8}}


def _dbc_with_dcdc(tmp_path):
    text = DBC_DEFAULT.read_text()
    text = text.replace("BU_: DRIVER HVSC", "BU_: DCDC DRIVER HVSC", 1)
    text = text.replace("\nBO_ 512 ECM_Fuel", DCDC_DBC + "\nBO_ 512 ECM_Fuel", 1)
    text += 'BA_ "GenMsgCycleTime" BO_ 1008 100;\n'
    path = tmp_path / "with_dcdc.dbc"
    path.write_text(text)
    return Network.from_file(path)


def test_add_an_ecu(tmp_path):
    network = _dbc_with_dcdc(tmp_path)
    log = can.BufferedReader()
    vehicle = Catalog().load("glider")
    # 3. the vehicle's ECUs include it (here: handed to the run, as a composer's build_ecus would)
    udds = load_cycle("udds")
    keep = udds.time_s <= 30.0
    first_30_s = Cycle("udds-30", udds.time_s[keep], udds.speed_m_per_s[keep], udds.grade[keep])
    result = run_lockstep(vehicle, first_30_s, network, listeners=[log], substitute=[DcdcEcu()])
    seen = [m for m in iter(lambda: log.get_message(0), None) if m.arbitration_id == 1008]
    assert len(seen) == 301  # 0..30 s every 100 ms
    volts = {}
    assert network.message("DCDC_Status").codec.decode(bytes(seen[-1].data), volts) >= 0
    assert volts["OutputVoltage"] == pytest.approx(14.2)  # the glider is moving at 30 s
    assert result.metrics["distance_km"] > 0


def test_add_a_vehicle(tmp_path):
    # 1. a YAML file beside the others, its name the file's stem; 2. nothing else for a known architecture
    text = (DIRECTORY / "glider.yaml").read_text().replace("name: glider", "name: glider-heavy", 1)
    (tmp_path / "glider-heavy.yaml").write_text(text.replace("mass_kg: 1500.0", "mass_kg: 1800.0", 1))
    catalog = Catalog(tmp_path)
    assert catalog.names() == ["glider-heavy"]
    heavy, base = catalog.load("glider-heavy"), Catalog().load("glider")
    t_heavy = vehicle_table(heavy, bus=False).table
    t_base = vehicle_table(base, bus=False).table
    assert t_heavy["udds"]["positive_wh_per_km"] > 1.1 * t_base["udds"]["positive_wh_per_km"]


class CountingBus(VirtualBus):
    """1. A python-can bus: any ``can.BusABC``; this one counts what it sends."""

    sent = 0

    def send(self, msg, timeout=None):
        type(self).sent += 1
        super().send(msg, timeout)


@pytest.mark.slow
@pytest.mark.realtime
def test_add_a_bus(monkeypatch):
    # 2. registered as python-can registers a plug-in from its `can.interface` entry point
    monkeypatch.setitem(can.interfaces.BACKENDS, "counting", (__name__, "CountingBus"))
    valid = frozenset(can.interfaces.VALID_INTERFACES | {"counting"})
    for module in (can.interfaces, can.util):  # python-can reads the list made at its import in both
        monkeypatch.setattr(module, "VALID_INTERFACES", valid)
    vehicle = Catalog().load("glider")
    result = run_realtime(vehicle, load_cycle("udds"), Network.from_file(DBC_DEFAULT), "counting",
                          "guide", duration_s=1.5)
    assert CountingBus.sent > 100 and result.timing["bus"] == "counting:guide"
