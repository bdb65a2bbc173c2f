"""Genset strategies of a series hybrid (docs/models.md §11), as small pure decisions.

- ``thermostatic``: on at or below ``soc_on``, off above ``soc_off``; when on,
  one constant electrical power, the genset's point of best combined
  efficiency. A cycle may have its own band (``bands``, ``GensetControlParams.
  for_cycle``): the study's remedy for series-base on the US06, "restricting
  the allowable SOC window to be ±3 %" (its 7.1; docs/models.md §11 (rev.)).
  Beyond docs/models.md, an option (``shortfall_assist``, off by default): the
  power is topped up to what the battery cannot give, the genset is also
  on while the battery falls short (below), and then, above ``soc_off``
  (where §11 has it off), it makes only what the battery cannot give, at least
  ``min_power_kw``: at the best power it would charge the battery into the top
  of its window, where regen is lost to the friction brake (series-base US06:
  1.8 MJ of friction braking against 0.4 MJ). Without it series-base (50 kW
  battery, 80 kW motor, a 37–38 kW genset) cannot follow the US06, with the
  study's ±3 % band too (4.8 mph behind): the band starts the genset more
  often but still stops it above the band while the motor asks for more than
  the battery's 50 kW. series-base's US06 band therefore turns the rule on
  (``SocBand.shortfall_assist``).
- ``load_following``: on if SOC < ``soc_on`` (SOC_min) or the battery cannot
  meet the bus demand; off only when SOC > SOC_min and the battery meets it.
  When on: demand − battery discharge limit (SOC above the minimum), or
  demand + a proportional charge toward ``soc_target`` (SOC below it); never
  below ``min_power_kw`` nor above the continuous rating.

Both keep the genset on (off) for at least ``min_on_s`` (``min_off_s``) after
a switch (``Switch``). The bus demand is the traction motor's DC power at the
driver's request plus the DC/DC accessory load. The battery "falls short"
of it ("cannot meet the demand") while the demand exceeds its discharge limit
or its energy above ``soc_on`` would not carry the demand for ``min_off_s``
(a genset switched off now may not restart sooner), and for ``assist_hold_s``
after either last held: the next acceleration would otherwise find the
battery alone (the US06 asks series-base for more than its 50 kW battery at
gaps of up to 112 s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from ecus.params import check_range

STRATEGIES = ("thermostatic", "load_following")


@dataclass(frozen=True)
class SocBand:
    """A thermostatic band (SOC, 0–1): on at or below ``soc_on``, off above ``soc_off``; and on
    that cycle the shortfall rule on or off (None: the strategy's ``shortfall_assist``)."""

    soc_on: float
    soc_off: float
    shortfall_assist: bool | None = None

    def __post_init__(self) -> None:
        check_range("soc_on", self.soc_on, lo=0.0, hi=1.0)
        check_range("soc_off", self.soc_off, lo=self.soc_on, hi=1.0, lo_open=True)


@dataclass(frozen=True)
class CycleBands:
    """Per-cycle thermostatic bands, by the cycle's name; None: the strategy's own band."""

    udds: SocBand | None = None
    hwfet: SocBand | None = None
    us06: SocBand | None = None

    def get(self, cycle_name: str) -> SocBand | None:
        return getattr(self, cycle_name, None) if cycle_name in CYCLE_BAND_NAMES else None


CYCLE_BAND_NAMES = ("udds", "hwfet", "us06")


@dataclass(frozen=True)
class GensetControlParams:
    """SOC thresholds (0–1), minimum on/off times and the load-following controller."""

    soc_on: float                     # thermostatic: on below; load-following: SOC_min
    soc_off: float                    # thermostatic: off above
    soc_target: float                 # load-following: the proportional controller's target
    soc_gain_kw_per_pct: float = 4.0  # load-following: charge power per SOC point below the target
    min_power_kw: float = 10.0        # load-following: never below when on
    min_on_s: float = 30.0
    min_off_s: float = 30.0
    assist_hold_s: float = 120.0      # the battery "falls short" this long after it last did
    bands: CycleBands = field(default_factory=CycleBands)  # thermostatic: a cycle's own band instead of soc_on/soc_off
    shortfall_assist: bool = False    # thermostatic: the shortfall rule (beyond docs/models.md §11)

    def __post_init__(self) -> None:
        check_range("soc_on", self.soc_on, lo=0.0, hi=1.0)
        check_range("soc_off", self.soc_off, lo=self.soc_on, hi=1.0, lo_open=True)
        check_range("soc_target", self.soc_target, lo=self.soc_on, hi=1.0)
        for name in ("soc_gain_kw_per_pct", "min_power_kw", "min_on_s", "min_off_s", "assist_hold_s"):
            check_range(name, getattr(self, name), lo=0.0)

    def for_cycle(self, cycle_name: str) -> GensetControlParams:
        """The thermostatic parameters on a cycle: its own band (``bands``) if it has one. The
        load-following strategy's SOC_min (``soc_on``) and target are not a band: unchanged."""
        band = self.bands.get(cycle_name)
        if band is None:
            return self
        assist = self.shortfall_assist if band.shortfall_assist is None else band.shortfall_assist
        return replace(self, soc_on=band.soc_on, soc_off=band.soc_off, shortfall_assist=assist,
                       soc_target=min(max(self.soc_target, band.soc_on), 1.0), bands=CycleBands())


@dataclass
class Switch:
    """The genset's on/off state with its minimum dwell times."""

    on: bool = False
    since_s: float = -math.inf
    switches: int = 0

    def request(self, t_s: float, want_on: bool, p: GensetControlParams) -> bool:
        """Apply ``want_on`` unless the genset switched less than the minimum time ago."""
        if want_on != self.on and t_s - self.since_s >= (p.min_on_s if self.on else p.min_off_s):
            self.on, self.since_s, self.switches = want_on, t_s, self.switches + 1
        return self.on


@dataclass
class Shortfall:
    """Whether the battery falls short of the bus demand: now, or within ``assist_hold_s``."""

    last_s: float = -math.inf

    def update(self, t_s: float, demand_w: float, discharge_w: float, energy_above_j: float,
               p: GensetControlParams) -> bool:
        """``energy_above_j``: the battery's energy above ``soc_on``."""
        if demand_w > discharge_w or demand_w * p.min_off_s > energy_above_j:
            self.last_s = t_s
        return t_s - self.last_s < p.assist_hold_s


def thermostatic_wants_on(p: GensetControlParams, on: bool, soc: float, battery_short: bool) -> bool:
    """Hysteresis between ``soc_on`` and ``soc_off``; with ``shortfall_assist`` also on while the
    battery falls short."""
    return (p.shortfall_assist and battery_short) or (soc <= p.soc_off if on else soc <= p.soc_on)


def thermostatic_power_w(p: GensetControlParams, soc: float, best_power_w: float, demand_w: float,
                         discharge_w: float, max_power_w: float) -> float:
    """The constant best power (docs/models.md §11). With ``shortfall_assist``: what the battery cannot
    give if that is more, and above ``soc_off`` (on only for the battery's shortfall) that
    shortfall, at least ``min_power_kw``."""
    if not p.shortfall_assist:
        return min(best_power_w, max_power_w)
    floor = best_power_w if soc <= p.soc_off else 1000.0 * p.min_power_kw
    return min(max(floor, demand_w - discharge_w), max_power_w)


def load_following_wants_on(p: GensetControlParams, soc: float, battery_short: bool) -> bool:
    return not (soc > p.soc_on and not battery_short)


def load_following_power_w(p: GensetControlParams, soc: float, demand_w: float, discharge_w: float,
                           max_power_w: float) -> float:
    """Electrical power to make while on, before the bus's absorption limit."""
    if soc > p.soc_on:
        power = demand_w - discharge_w
    else:
        power = demand_w + 1000.0 * p.soc_gain_kw_per_pct * 100.0 * (p.soc_target - soc)
    return min(max(power, 1000.0 * p.min_power_kw), max_power_w)
