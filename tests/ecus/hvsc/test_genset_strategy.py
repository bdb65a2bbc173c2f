"""Genset strategies (MODELS.md §11): thresholds, load following, the 30 s minimum on/off times."""

import pytest

from ecus.hvsc import genset_strategy as st

P = st.GensetControlParams(soc_on=0.40, soc_off=0.80, soc_target=0.45, soc_gain_kw_per_pct=4.0)


def test_thermostatic_hysteresis():
    def wants(on, soc, short=False):
        return st.thermostatic_wants_on(P, on, soc, short)
    assert wants(False, 0.40) and not wants(False, 0.41)
    assert wants(True, 0.79) and wants(True, 0.80) and not wants(True, 0.801)
    assert wants(False, 0.60, short=True)   # the battery cannot meet the demand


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
