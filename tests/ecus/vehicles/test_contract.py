"""The shipped vehicles keep the bench's contract (``hil/vehicles.py``): every vehicle is a ``Vehicle``,
each method of a protocol it satisfies takes the protocol's parameters, the optional capabilities are
where the procedures expect them, and ``hil.study.tables`` is the one way a table is computed."""

from __future__ import annotations

import inspect
from types import SimpleNamespace

import pytest

import hil.runtime.runner
from hil import vehicles
from hil.runtime.runner import Bench
from hil.study.tables import TableBench, vehicle_table
from hil.vehicles import (HasPerformance, HasValidationVariants, KeepsChargeBalancedRuns, PlotsJ1711, PlotsRun,
                          ProcedureBench, Vehicle, load_vehicle, vehicle_names)

CAPABILITIES = (HasPerformance, PlotsRun, PlotsJ1711, HasValidationVariants)


def _methods(protocol) -> dict[str, inspect.Signature]:
    return {name: inspect.signature(member) for name, member in vars(protocol).items()
            if inspect.isfunction(member) and not name.startswith("_")}


def signature_drift(protocol, obj) -> list[str]:
    """How ``obj``'s methods differ from ``protocol``'s: each protocol parameter by name and in order;
    any further parameter of ``obj`` must have a default."""
    drift = []
    for name, wanted in _methods(protocol).items():
        method = getattr(obj, name, None)
        if method is None:
            drift.append(f"{name}: missing")
            continue
        want = [p for p in wanted.parameters if p != "self"]
        have = list(inspect.signature(method).parameters.values())
        if [p.name for p in have[:len(want)]] != want:
            drift.append(f"{name}{inspect.signature(method)}: expected parameters {want}")
        extra = [p.name for p in have[len(want):] if p.default is inspect.Parameter.empty]
        if extra:
            drift.append(f"{name}: parameters {extra} have no default")
    return drift


@pytest.fixture(scope="module")
def shipped():
    return {name: load_vehicle(name) for name in vehicle_names()}


def test_every_shipped_vehicle_keeps_the_contract_of_each_protocol_it_satisfies(shipped):
    drift = {}
    for name, vehicle in shipped.items():
        assert isinstance(vehicle, Vehicle), name
        for protocol in (Vehicle, *[c for c in CAPABILITIES if isinstance(vehicle, c)]):
            drift.update({f"{name} {protocol.__name__}": d for d in [signature_drift(protocol, vehicle)] if d})
    assert drift == {}


def test_the_drift_check_finds_a_table_of_the_old_shape():
    class Old:
        name = "old"

        def build_ecus(self, cycle):
            return []

        def metrics(self, history, cycle):
            return {}, 0

        def table(self, run, load_cycle):
            return {}

    assert signature_drift(Vehicle, Old()) == ["table(run, load_cycle): expected parameters ['bench']",
                                               "table: parameters ['load_cycle'] have no default"]


def test_the_bench_is_what_the_procedures_may_ask_for():
    assert signature_drift(ProcedureBench, Bench(SimpleNamespace(name="x"))) == []


def test_capabilities_are_where_the_procedures_expect_them(shipped):
    by_kind = {name: {c.__name__ for c in CAPABILITIES if isinstance(v, c)} for name, v in shipped.items()}
    assert by_kind["glider"] == {"PlotsRun"}
    assert by_kind["conv-100kw"] == {"HasPerformance", "PlotsRun", "HasValidationVariants"}
    assert by_kind["bev"] == by_kind["conv-100kw"]
    for name in ("series-phev", "pttr-phev", "pttr-hev"):
        assert by_kind[name] == {"HasPerformance", "PlotsRun", "PlotsJ1711", "HasValidationVariants"}, name
    assert isinstance(shipped["pttr-hev"], KeepsChargeBalancedRuns)
    assert not isinstance(shipped["conv-100kw"], KeepsChargeBalancedRuns)


def test_the_accessors_give_nothing_for_a_vehicle_without_the_capability(shipped):
    glider, car = shipped["glider"], shipped["conv-100kw"]
    assert vehicles.j1711_plotter(glider) is None
    assert vehicles.validation_variants(glider) == {} and vehicles.kept_runs(glider) == {}
    assert vehicles.run_plotter(car) == car.plot
    assert vehicles.validation_variants(car) == car.validation_variants() != {}
    hybrid = shipped["pttr-hev"]
    assert vehicles.j1711_plotter(hybrid) == hybrid.plot_j1711 and vehicles.kept_runs(hybrid) == {}
    hybrid.cs_runs = {"udds": "kept"}
    assert vehicles.kept_runs(hybrid) == {"udds": "kept"}


def test_vehicle_table_hands_the_procedure_a_bench_that_keeps_each_named_run_once(monkeypatch):
    ran = []

    def fake(bus):
        def run(vehicle, cycle, network, progress=None):
            ran.append((cycle.name, bus))
            return SimpleNamespace(cycle=cycle.name)
        return run

    monkeypatch.setattr(hil.runtime.runner, "run_lockstep", fake(True))
    monkeypatch.setattr(hil.runtime.runner, "run_direct", fake(False))

    class Procedure:
        name = "fake"

        def table(self, bench):
            assert isinstance(bench, TableBench)
            bench.run("hwfet"), bench.run("udds"), bench.run("hwfet")
            bench.run(bench.make_cycle("acceleration", [0.0, 1.0], [30.0, 30.0]))
            return {"rows": 2}

    done = vehicle_table(Procedure(), bus=False)
    assert done.table == {"rows": 2}
    assert ran == [("hwfet", False), ("udds", False), ("acceleration", False)]
    assert list(done.bench.named_runs) == ["hwfet", "udds"]
    assert done.bench.named_runs["udds"].cycle == "udds"
