"""The schema of a vehicle file: one section per component, validated on load."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ecus.driver.follower import DriverParams
from ecus.hvsc.brakes import BrakeParams, max_brake_force_n
from ecus.hvsc.electric import ElectricHvscParams
from ecus.hvsc.genset_strategy import CYCLE_BAND_NAMES
from ecus.hvsc.monitor import MonitorParams, soc_rate_bound_pct_per_s
from ecus.hvsc.parallel_modes import ParallelControlParams
from ecus.params import check_range
from ecus.plant.battery import BatteryParams, energy_wh, peak_power_w
from ecus.plant.engine import EngineParams
from ecus.plant.fuels import CHARGER_EFF
from ecus.plant.gearbox import GearboxParams
from ecus.plant.glider import GliderParams
from ecus.plant.ideal_drive import IdealDriveParams
from ecus.plant.motor import MotorParams
from ecus.plant.reducer import ReducerParams

#: architecture → the sections it needs besides ``glider``
ARCHITECTURES = {"glider": ("ideal_drive",), "conventional": ("engine", "gearbox"),
                 "electric": ("motor", "battery", "reducer", "hvsc"),
                 "series": ("engine", "generator", "motor", "battery", "reducer", "hvsc"),
                 "parallel": ("engine", "gearbox", "motor", "battery", "hvsc", "parallel")}


@dataclass(frozen=True)
class VehicleParams:
    """A vehicle file. ``architecture`` picks how the sections compose into ECUs."""

    name: str
    description: str
    architecture: str
    glider: GliderParams
    driver: DriverParams = field(default_factory=DriverParams)
    brakes: BrakeParams = field(default_factory=BrakeParams)
    monitor: MonitorParams = field(default_factory=MonitorParams)  # the HVSC's input monitoring
    accessory_w: float = 600.0
    ideal_drive: IdealDriveParams | None = None
    engine: EngineParams | None = None
    gearbox: GearboxParams | None = None
    motor: MotorParams | None = None
    generator: MotorParams | None = None  # the series genset's machine
    battery: BatteryParams | None = None
    reducer: ReducerParams | None = None
    hvsc: ElectricHvscParams | None = None
    parallel: ParallelControlParams | None = None  # a parallel hybrid's coupling and mode rules
    charger_eff: float = CHARGER_EFF     # grid AC → battery DC (plug-in vehicles)
    plug_in: bool = False                # charge-depleting runs and the utility factor (docs/models.md §9)

    def __post_init__(self) -> None:
        if self.architecture not in ARCHITECTURES:
            raise ValueError(f"architecture: expected one of {', '.join(ARCHITECTURES)}, got {self.architecture!r}")
        for section in ARCHITECTURES[self.architecture]:
            if getattr(self, section) is None:
                raise ValueError(f"{section}: missing section, needed by architecture {self.architecture!r}")
        check_range("accessory_w", self.accessory_w, lo=0.0)
        if self.hvsc is not None and (self.hvsc.strategy is None) == (self.architecture == "series"):
            raise ValueError(f"hvsc.strategy: {'needed' if self.architecture == 'series' else 'not used'} "
                             f"by architecture {self.architecture!r}")
        if self.architecture == "series" and self.hvsc is not None and self.battery is not None:
            self._check_bands()
        if self.architecture == "parallel" and self.parallel.coupling == "rear_axle" and self.reducer is None:
            raise ValueError("reducer: missing section, needed by a rear-axle (through-the-road) machine")
        check_range("charger_eff", self.charger_eff, lo=0.0, hi=1.0, lo_open=True)

    def hvsc_monitor(self) -> MonitorParams:
        """The HVSC's monitoring, its SOC rate bound worked out from the pack where the file leaves it."""
        m = self.monitor
        if m.soc_rate_max_pct_per_s is not None or self.battery is None:
            return m
        rate = soc_rate_bound_pct_per_s(peak_power_w(self.battery), energy_wh(self.battery))
        return dataclasses.replace(m, soc_rate_max_pct_per_s=rate)

    def _check_bands(self) -> None:
        """A cycle's genset band (hvsc.genset.bands) inside the battery's window (battery.soc_min–soc_max)."""
        b = self.battery
        for name in CYCLE_BAND_NAMES:
            band = self.hvsc.genset.bands.get(name)
            if band is None:
                continue
            for key in ("soc_on", "soc_off"):
                value = getattr(band, key)
                if not b.soc_min <= value <= b.soc_max:
                    raise ValueError(f"hvsc.genset.bands.{name}.{key}: expected a value within the battery's "
                                     f"window {b.soc_min:g}–{b.soc_max:g}, got {value:g}")


def pedal_brake_n(p: VehicleParams) -> float:
    """The friction brake force at full brake pedal (N), as the HVSC asks for it: the force the brakes
    give when they follow the pedal directly (the VDS's fallback when the brake command is lost)."""
    return max_brake_force_n(p.brakes, p.glider.mass_kg)
