"""The schema of a vehicle file: one section per component, validated on load."""

from __future__ import annotations

from dataclasses import dataclass, field

from ecus.driver.follower import DriverParams
from ecus.hvsc.wheel_torque import BrakeParams
from ecus.plant.glider import GliderParams
from ecus.plant.ideal_drive import IdealDriveParams

ARCHITECTURES = ("glider",)


@dataclass(frozen=True)
class VehicleParams:
    """A vehicle file. ``architecture`` picks how the sections compose into ECUs."""

    name: str
    description: str
    architecture: str
    glider: GliderParams
    driver: DriverParams = field(default_factory=DriverParams)
    brakes: BrakeParams = field(default_factory=BrakeParams)
    ideal_drive: IdealDriveParams | None = None

    def __post_init__(self) -> None:
        if self.architecture not in ARCHITECTURES:
            raise ValueError(f"architecture: expected one of {', '.join(ARCHITECTURES)}, got {self.architecture!r}")
