"""The direct path (``--no-bus``) against the bus path: every shipped vehicle, within 0.5 %."""

from __future__ import annotations

import pytest

from hil.cycles import load_cycle, truncate
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runner import run_lockstep
from hil.vehicles import load_vehicle, vehicle_names

SEGMENT_S = 250.0  # the UDDS's first hill: launches, cruise, braking to a stop
TOLERANCE = 0.005


def comparable(metrics: dict) -> dict[str, float]:
    """Per-km results worth comparing; error figures (near zero by design) are compared absolutely."""
    return {k: v for k, v in metrics.items() if isinstance(v, float) and not k.endswith("_error_pct")
            and k != "max_speed_error_mph" and abs(v) > 1e-9}


@pytest.fixture(scope="module")
def network():
    return Network.from_file(DBC_DEFAULT)


@pytest.mark.parametrize("name", vehicle_names())
def test_the_direct_path_equals_the_bus_path(name, network):
    cycle = truncate(load_cycle("udds"), SEGMENT_S)
    on_bus = run_lockstep(load_vehicle(name), cycle, network)
    direct = run_lockstep(load_vehicle(name), cycle, network, bus=False)
    assert direct.mode == "direct" and direct.trace_misses == on_bus.trace_misses
    a, b = comparable(on_bus.metrics), comparable(direct.metrics)
    assert a.keys() == b.keys() and len(a) >= 3
    off = {k: b[k] / a[k] - 1 for k in a if abs(b[k] / a[k] - 1) > TOLERANCE}
    assert not off, f"{name}: direct differs from the bus path by more than 0.5 %: {off}"
    if "energy_balance_error_pct" in on_bus.metrics:
        assert abs(direct.metrics["energy_balance_error_pct"]) < 0.5


def test_the_direct_path_refuses_logs_and_a_wire(network, tmp_path):
    from hil.errors import HilError
    with pytest.raises(HilError, match="--no-bus sends no frames"):
        run_lockstep(load_vehicle("glider"), truncate(load_cycle("udds"), 30), network,
                     logs=[tmp_path / "x.log"], bus=False)
