"""Fault injection between the ECU hosts and the bus, scheduled in run time and aimed at a message, a
signal or a node.

A spec is ``KIND:TARGET@START[+DURATION][,key=value...]`` (:mod:`hil.faults.spec`); the kinds are
classes in a table (:mod:`hil.faults.registry`, :mod:`hil.faults.kinds`), listed with their targets
and options in docs/faults.md. Specs come from ``hil run --fault SPEC``, a YAML scenario file
(:mod:`hil.faults.scenario`) or pytest (``hil.pytest_plugin``). A :class:`FaultInjector` wraps each
endpoint a runtime opens in a :class:`hil.buses.faulty.FaultyBus` (a ``can.BusABC``), so the same
faults work in lockstep and real time. Its time is the run's: the lockstep virtual clock
(deterministic), or the wall clock from tick 0 in real time. In a run in several processes each
process injects the specs acting at its own endpoint (:meth:`Fault.acts_at`,
:mod:`hil.runtime.processes`); ``hil gateway`` injects on the frames it forwards between two buses
(:mod:`hil.runtime.gateway`).
"""

from hil.faults import kinds  # noqa: F401  (registers the shipped kinds)
from hil.faults.injector import FaultInjector
from hil.faults.registry import MESSAGE, NODE, REGISTRY, SIGNAL, Fault, Frame, Option, Outcome, kind_class, register
from hil.faults.scenario import fault_specs, load_scenario
from hil.faults.spec import (FaultSpec, FaultSpecError, check_fault, check_fault_times, integer_option,
                             number_option, parse_fault, parse_time_s, time_option)
from hil.faults.table import kind_names, kinds_sentence

__all__ = ["MESSAGE", "NODE", "REGISTRY", "SIGNAL", "Fault", "FaultInjector", "FaultSpec", "FaultSpecError",
           "Frame", "Option", "Outcome", "check_fault", "check_fault_times", "fault_specs", "integer_option",
           "kind_class", "kind_names", "kinds_sentence", "load_scenario", "number_option", "parse_fault",
           "parse_time_s", "register", "time_option"]
