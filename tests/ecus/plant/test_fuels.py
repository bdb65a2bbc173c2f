import pytest

from ecus.plant import fuels


def test_mpgge_and_range_definitions():
    wh_per_mile = 33300.0 / 30.0
    assert fuels.mpgge(wh_per_mile / 1.609344) == pytest.approx(30.0)


def test_range_from_the_tank_of_the_vehicles_own_fuel():
    # docs/models.md §9 (rev.): 10 US gal x density x LHV
    assert fuels.tank_energy_wh(fuels.fuel("E10")) == pytest.approx(323_100, rel=1e-3)
    assert fuels.tank_energy_wh(fuels.fuel("E85")) == pytest.approx(237_100, rel=1e-3)
    assert fuels.tank_energy_wh(fuels.fuel("B20")) == pytest.approx(37.8541 * 0.855 * 11550.0)
    assert fuels.tank_range_km(323.1, fuels.fuel("E10")) == pytest.approx(1000.0, rel=1e-3)
    assert fuels.tank_range_km(323.1, fuels.fuel("E85")) < 0.75 * fuels.tank_range_km(323.1, fuels.fuel("E10"))


def test_ghg_factors():
    assert fuels.wtw_ghg_g_per_km(500.0, fuels.fuel("E10")) == pytest.approx(161.0)
    assert fuels.ENERGIES["grid"].wtw_ghg_g_per_kwh == 648.0
    assert fuels.fuel("B20").wtw_peu_kwh_per_kwh == pytest.approx(0.859)


def test_unknown_fuel():
    with pytest.raises(ValueError, match="expected one of E10, E85, B20, got 'H2'"):
        fuels.fuel("H2")
