"""The vehicles of the study: ``ecus/vehicles/*.yaml``, served to the bench as a catalog.

``catalog`` is registered under the entry-point group ``powertrain_hil.vehicles``.
"""

from __future__ import annotations

from collections.abc import Mapping
from importlib import import_module
from pathlib import Path
from typing import Any

from ecus.vehicles.loader import VehicleFileError, load_file
from ecus.vehicles.params import VehicleParams

DIRECTORY = Path(__file__).resolve().parent

#: architecture → "module:Class" composing the ECUs, imported on first use
COMPOSERS = {"glider": "ecus.vehicles.glider:GliderVehicle",
             "conventional": "ecus.vehicles.conventional:ConventionalVehicle",
             "electric": "ecus.vehicles.bev:ElectricVehicle",
             "series": "ecus.vehicles.series:SeriesVehicle",
             "parallel": "ecus.vehicles.parallel:ParallelVehicle"}


def _composer(architecture: str):
    module, _, cls = COMPOSERS[architecture].partition(":")
    return getattr(import_module(module), cls)


class Catalog:
    """Vehicles found as YAML files in one directory."""

    def __init__(self, directory: Path = DIRECTORY) -> None:
        self.directory = directory

    def names(self) -> list[str]:
        return sorted(p.stem for p in self.directory.glob("*.yaml"))

    def params(self, name: str, overrides: Mapping[str, Any] | None = None) -> VehicleParams:
        path = self.directory / f"{name}.yaml"
        params = load_file(VehicleParams, path, overrides)
        if params.name != name:
            raise VehicleFileError(f"{path}: name is {params.name!r}, expected the file's stem {name!r}")
        return params

    def load(self, name: str, overrides: Mapping[str, Any] | None = None):
        params = self.params(name, overrides)
        return _composer(params.architecture)(params)


catalog = Catalog()
