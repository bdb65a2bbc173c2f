"""Fuels and grid electricity (docs/models.md §8): well-to-wheel factors, heating values, tank range."""

from __future__ import annotations

from dataclasses import dataclass

from ecus.units import L_PER_US_GAL, M_PER_MILE, WH_PER_GAL_GASOLINE_EQUIV

TANK_US_GAL = 10.0
CHARGER_EFF = 0.87  # grid AC → battery DC


@dataclass(frozen=True)
class Energy:
    """One energy carrier. GHG in g CO2e per kWh delivered to the vehicle."""

    name: str
    wtw_ghg_g_per_kwh: float
    upstream_pe_kwh_per_kwh: float
    downstream_pe_kwh_per_kwh: float
    lhv_wh_per_kg: float | None
    density_kg_per_l: float | None

    @property
    def wtw_peu_kwh_per_kwh(self) -> float:
        return self.upstream_pe_kwh_per_kwh + self.downstream_pe_kwh_per_kwh


ENERGIES = {e.name: e for e in (
    Energy("E10", 322.0, 0.044, 0.94, 11440.0, 0.746),
    Energy("E85", 261.0, 0.056, 0.26, 7960.0, 0.787),
    Energy("B20", 288.0, 0.049, 0.81, 11550.0, 0.855),
    Energy("grid", 648.0, 0.034, 0.0, None, None),
)}
FUELS = tuple(n for n, e in ENERGIES.items() if e.lhv_wh_per_kg is not None)


def fuel(name: str) -> Energy:
    """A liquid fuel by name; ``ValueError`` names the choices."""
    if name not in FUELS:
        raise ValueError(f"expected one of {', '.join(FUELS)}, got {name!r}")
    return ENERGIES[name]


def wtw_ghg_g_per_km(energy_wh_per_km: float, carrier: Energy) -> float:
    return energy_wh_per_km / 1000.0 * carrier.wtw_ghg_g_per_kwh


def tank_energy_wh(carrier: Energy, tank_us_gal: float = TANK_US_GAL) -> float:
    """Energy of a full tank of the fuel itself (Wh): volume × density × lower heating value (docs/models.md §9
    rev.; E10 323.1 kWh, E85 237.1 kWh, B20 373.8 kWh for 10 US gal)."""
    assert carrier.density_kg_per_l is not None and carrier.lhv_wh_per_kg is not None
    return tank_us_gal * L_PER_US_GAL * carrier.density_kg_per_l * carrier.lhv_wh_per_kg


def tank_range_km(fuel_wh_per_km: float, carrier: Energy, tank_us_gal: float = TANK_US_GAL) -> float:
    """Range (km) on a full tank of the vehicle's own fuel at a consumption (Wh/km)."""
    return tank_energy_wh(carrier, tank_us_gal) / fuel_wh_per_km


def mpgge(fuel_wh_per_km: float) -> float:
    """Miles per gasoline-gallon equivalent (33.3 kWh/gal)."""
    return WH_PER_GAL_GASOLINE_EQUIV / (fuel_wh_per_km * M_PER_MILE / 1000.0)
