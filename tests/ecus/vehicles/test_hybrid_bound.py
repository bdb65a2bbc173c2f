"""The table's least-fuel rows are taken at the SOC change of the charge-balanced runs beside them."""

from types import SimpleNamespace

from ecus.vehicles import hybrid
from hil.vehicles import load_vehicle


def test_the_bound_carries_each_runs_soc_change(monkeypatch):
    """A CS run balanced within 1 % of its fuel energy may draw battery energy worth about 3 % of fuel:
    its bound is the least fuel to the same end SOC (pttr-phev's ECMS, UDDS: 404.6 Wh/km drawing
    0.0048 of SOC, against 410.8 to that SOC and 418.8 to the start), not to the start."""
    asked = {}

    def bound(params, cycle, soc_change=0.0, **_):
        asked[cycle] = soc_change
        return {"fuel_wh_per_km": 400.0, "engine_shaft_wh_per_km": 150.0, "distance_km": 10.0}

    monkeypatch.setattr(hybrid, "cs_fuel_bound", bound)
    car = load_vehicle("pttr-phev")
    car.cs_runs = {"udds": SimpleNamespace(metrics={"soc_start": 0.125, "soc_end": 0.12}),
                   "hwfet": SimpleNamespace(metrics={"soc_start": 0.11, "soc_end": 0.111})}
    car.fuel_bound(SimpleNamespace(cycle=lambda name: name))
    assert abs(asked["udds"] + 0.005) < 1e-12
    assert abs(asked["hwfet"] - 0.001) < 1e-12
    assert asked["us06"] == 0.0   # no run: charge sustaining to the start
