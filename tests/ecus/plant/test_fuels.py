import pytest

from ecus.plant import fuels


def test_mpgge_and_range_definitions():
    wh_per_mile = 33300.0 / 30.0
    assert fuels.mpgge(wh_per_mile / 1.609344) == pytest.approx(30.0)
    assert fuels.tank_range_km(333.0) == pytest.approx(1000.0)


def test_ghg_factors():
    assert fuels.wtw_ghg_g_per_km(500.0, fuels.fuel("E10")) == pytest.approx(161.0)
    assert fuels.ENERGIES["grid"].wtw_ghg_g_per_kwh == 648.0
    assert fuels.fuel("B20").wtw_peu_kwh_per_kwh == pytest.approx(0.859)


def test_unknown_fuel():
    with pytest.raises(ValueError, match="expected one of E10, E85, B20, got 'H2'"):
        fuels.fuel("H2")
