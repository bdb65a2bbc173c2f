"""The direct path (``--no-bus``) against the bus path: every shipped vehicle, within 0.5 %."""

from __future__ import annotations

import pytest

from hil.cycles import load_cycle, truncate
from hil.network import Network
from hil.paths import DBC_DEFAULT
from hil.runtime.runner import run_direct, run_lockstep
from hil.vehicles import load_vehicle, vehicle_names

SEGMENT_S = 250.0  # the UDDS's first hill: launches, cruise, braking to a stop
TOLERANCE = 0.005


#: a hybrid's net battery energy is a small difference of large flows (genset in, motor out): compared
#: against the larger of its fuel energy and itself (a charge-depleting plug-in burns next to no fuel)
NET_BATTERY = ("net_battery_wh_per_km", "battery_dc_wh_per_km", "charge_balance_pct")


#: tick counts of the engine at near-zero output, and the fuel breakdown priced from them (a pedal threshold
#: crossed a tick earlier or later moves them by 10 ms a crossing; the power-loss car crosses it some 300
#: times a UDDS): the fuel itself, ``fuel_wh_per_km``, is compared
TICK_COUNTS = ("idle_s", "decel_s", "idle_decel_fuel_wh_per_km")


def comparable(metrics: dict) -> dict[str, float]:
    """Per-km results worth comparing; error figures (near zero by design) are compared absolutely."""
    hybrid = (metrics.get("fuel_wh_per_km") or 0.0) > 0.0
    return {k: v for k, v in metrics.items() if isinstance(v, float) and not k.endswith("_error_pct")
            and k != "max_speed_error_mph" and k not in TICK_COUNTS and abs(v) > 1e-9
            and not (hybrid and k in NET_BATTERY)}


@pytest.fixture(scope="module")
def network():
    return Network.from_file(DBC_DEFAULT)


#: the quick tier (-m "not slow") compares two vehicles; every other vehicle (5-10 s each) is slow
QUICK = ("glider", "conv-100kw")


@pytest.mark.parametrize("name", [n if n in QUICK else pytest.param(n, marks=pytest.mark.slow) for n in vehicle_names()])
def test_the_direct_path_equals_the_bus_path(name, network):
    cycle = truncate(load_cycle("udds"), SEGMENT_S)
    on_bus = run_lockstep(load_vehicle(name), cycle, network)
    direct = run_direct(load_vehicle(name), cycle, network)
    assert direct.mode == "direct" and direct.trace_misses == on_bus.trace_misses
    a, b = comparable(on_bus.metrics), comparable(direct.metrics)
    assert a.keys() == b.keys() and len(a) >= 3
    off = {k: b[k] / a[k] - 1 for k in a if abs(b[k] / a[k] - 1) > TOLERANCE}
    assert not off, f"{name}: direct differs from the bus path by more than 0.5 %: {off}"
    if "net_battery_wh_per_km" in a.keys() ^ on_bus.metrics.keys():
        net = direct.metrics["net_battery_wh_per_km"] - on_bus.metrics["net_battery_wh_per_km"]
        scale = max(on_bus.metrics["fuel_wh_per_km"], abs(on_bus.metrics["net_battery_wh_per_km"]))
        assert abs(net) < TOLERANCE * scale, f"{name}: net battery differs by {net}"
    if "energy_balance_error_pct" in on_bus.metrics:
        assert abs(direct.metrics["energy_balance_error_pct"]) < 0.5


def test_the_direct_path_has_no_frames_to_listen_to(network):
    from hil.errors import HilError
    from hil.runtime.direct import DirectRun
    with DirectRun(network, load_vehicle("glider").build_ecus(load_cycle("udds"))) as run, \
            pytest.raises(HilError, match="--no-bus sends no frames"):
        run.add_listener(lambda msg: None)
