"""The HVSC's friction-brake request: brake pedal × the maximum brake force (docs/models.md §7)."""

from __future__ import annotations

from dataclasses import dataclass

from ecus.params import check_range
from ecus.units import G_M_PER_S2


@dataclass(frozen=True)
class BrakeParams:
    """The force at full brake pedal is ``max_decel_g`` × g × test mass."""

    max_decel_g: float = 0.9

    def __post_init__(self) -> None:
        check_range("max_decel_g", self.max_decel_g, lo=0.0, hi=2.0, lo_open=True)


def max_brake_force_n(p: BrakeParams, mass_kg: float) -> float:
    return p.max_decel_g * G_M_PER_S2 * mass_kg


def set_brake_command(out: dict, brake_pedal_pct: float, max_force_n: float) -> None:
    """Fill ``HVSC_BrakeCmd`` values from the brake pedal."""
    out["FrictionBrakeReq"] = brake_pedal_pct / 100.0 * max_force_n
    out["BrakeLightReq"] = 1 if brake_pedal_pct > 0.0 else 0
