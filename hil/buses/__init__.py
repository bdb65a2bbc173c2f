"""Buses the bench runs on. Every one is a ``can.BusABC``."""

from hil.buses.faulty import FaultyBus
from hil.buses.lockstep import LockstepBus, LockstepChannel

__all__ = ["FaultyBus", "LockstepBus", "LockstepChannel"]
