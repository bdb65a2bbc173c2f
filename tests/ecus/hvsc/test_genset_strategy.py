"""Genset strategies (docs/models.md §11): thresholds, load following, the 30 s minimum on/off times."""

import pytest

from ecus.hvsc import genset_strategy as st

P = st.GensetControlParams(soc_on=0.40, soc_off=0.80, soc_target=0.45, soc_gain_kw_per_pct=4.0,
                           shortfall_assist=True)
PLAIN = st.GensetControlParams(soc_on=0.40, soc_off=0.80, soc_target=0.45)   # docs/models.md §11 as written
BANDED = st.GensetControlParams(soc_on=0.40, soc_off=0.80, soc_target=0.45,
                                bands=st.CycleBands(us06=st.SocBand(0.57, 0.63, shortfall_assist=True)))


def test_thermostatic_hysteresis():
    def wants(on, soc, short=False):
        return st.thermostatic_wants_on(P, on, soc, short)
    assert wants(False, 0.40) and not wants(False, 0.41)
    assert wants(True, 0.79) and wants(True, 0.80) and not wants(True, 0.801)
    assert wants(False, 0.60, short=True)   # the battery cannot meet the demand


def test_without_the_shortfall_rule_the_thermostat_is_the_spec():
    assert not PLAIN.shortfall_assist                        # off unless asked for
    assert not st.thermostatic_wants_on(PLAIN, False, 0.60, True)
    assert not st.thermostatic_wants_on(PLAIN, True, 0.81, True)
    assert st.thermostatic_wants_on(PLAIN, True, 0.80, False)
    # one constant power whatever the demand, capped at the top of the operating line
    assert st.thermostatic_power_w(PLAIN, 0.6, 33e3, 86e3, 50e3, 38e3) == 33e3
    assert st.thermostatic_power_w(PLAIN, 0.81, 33e3, 65e3, 50e3, 38e3) == 33e3
    assert st.thermostatic_power_w(PLAIN, 0.6, 40e3, 20e3, 50e3, 38e3) == 38e3


def test_a_cycle_band_replaces_the_thresholds_on_that_cycle_only():
    us06 = BANDED.for_cycle("us06")
    assert (us06.soc_on, us06.soc_off, us06.shortfall_assist) == (0.57, 0.63, True)
    assert us06.soc_target == 0.57 and us06.bands == st.CycleBands()
    for other in ("udds", "hwfet", "us06-128", "acceleration", "bands"):
        assert BANDED.for_cycle(other) is BANDED
    # inside the band's hysteresis: 0.58 starts nothing with the US06 band, a 0.565 start does;
    # on, it runs to 0.63 and stops above (where the 40–80 % band would keep it on)
    assert not st.thermostatic_wants_on(us06, False, 0.58, False)
    assert st.thermostatic_wants_on(us06, False, 0.57, False)
    assert st.thermostatic_wants_on(us06, True, 0.63, False) and not st.thermostatic_wants_on(us06, True, 0.631, False)
    assert st.thermostatic_wants_on(BANDED, True, 0.631, False)
    # the band's own shortfall setting: None keeps the strategy's
    inherit = st.GensetControlParams(soc_on=0.40, soc_off=0.80, soc_target=0.45, shortfall_assist=True,
                                     bands=st.CycleBands(us06=st.SocBand(0.57, 0.63)))
    assert inherit.for_cycle("us06").shortfall_assist is True


@pytest.mark.parametrize("on,off,key", [(0.63, 0.57, "soc_off"), (0.6, 0.6, "soc_off"), (-0.1, 0.6, "soc_on"),
                                         (0.57, 1.2, "soc_off"), (float("nan"), 0.6, "soc_on")])
def test_bad_bands_name_the_key(on, off, key):
    with pytest.raises(ValueError, match=f"^{key}: expected"):
        st.SocBand(on, off)


def test_shortfall_holds_for_two_minutes():
    short = st.Shortfall()
    assert not short.update(0.0, 40e3, 50e3, 1.3e6, P)
    assert short.update(1.0, 60e3, 50e3, 1e9, P)          # beyond the discharge limit
    assert short.update(120.9, 10e3, 50e3, 1e9, P) and not short.update(121.0, 10e3, 50e3, 1e9, P)
    assert short.update(122.0, 40e3, 50e3, 1.1e6, P)     # 40 kW for 30 s is more than 1.1 MJ above soc_on


def test_thermostatic_power():
    assert st.thermostatic_power_w(P, 0.6, 33e3, 20e3, 50e3, 38e3) == 33e3    # the constant best point
    assert st.thermostatic_power_w(P, 0.6, 33e3, 86e3, 50e3, 38e3) == 36e3    # what the battery cannot give
    assert st.thermostatic_power_w(P, 0.6, 33e3, 99e3, 50e3, 38e3) == 38e3
    # above soc_off (on for the battery's shortfall): the shortfall, never below the minimum power
    assert st.thermostatic_power_w(P, 0.81, 33e3, 65e3, 50e3, 38e3) == 15e3
    assert st.thermostatic_power_w(P, 0.81, 33e3, 20e3, 50e3, 38e3) == 10e3


def test_load_following_switching():
    assert st.load_following_wants_on(P, 0.39, False)                 # SOC below SOC_min
    assert st.load_following_wants_on(P, 0.60, True)                  # battery cannot meet the demand
    assert not st.load_following_wants_on(P, 0.60, False)


def test_load_following_power():
    top = 38e3
    assert st.load_following_power_w(P, 0.6, 65e3, 50e3, top) == 15e3     # demand − battery peak
    assert st.load_following_power_w(P, 0.6, 52e3, 50e3, top) == 10e3     # never below the minimum
    assert st.load_following_power_w(P, 0.6, 99e3, 50e3, top) == top      # nor above the rating
    assert st.load_following_power_w(P, 0.40, 5e3, 0.0, top) == pytest.approx(25e3)  # demand + 4 kW/point × 5
    assert st.load_following_power_w(P, 0.35, 30e3, 0.0, top) == top


def test_switch_keeps_30_s_minimum_times():
    sw = st.Switch()
    assert sw.request(0.0, True, P)              # no history: may switch at once
    assert sw.request(29.99, False, P)           # on for less than 30 s: stays on
    assert not sw.request(30.0, False, P)
    assert not sw.request(45.0, True, P)         # off for 15 s: stays off
    assert sw.request(60.0, True, P) and sw.switches == 3


def test_params_are_checked():
    with pytest.raises(ValueError, match="soc_off"):
        st.GensetControlParams(soc_on=0.5, soc_off=0.4, soc_target=0.5)
    with pytest.raises(ValueError, match="soc_target"):
        st.GensetControlParams(soc_on=0.4, soc_off=0.8, soc_target=0.3)
