"""Exact constants and unit conversions (SI inside; suffixes at the edges)."""

import math

G_M_PER_S2 = 9.81            # docs/models.md constants
AIR_DENSITY_KG_PER_M3 = 1.2
M_PER_MILE = 1609.344
M_PER_S_PER_MPH = 0.44704
L_PER_US_GAL = 3.78541
WH_PER_GAL_GASOLINE_EQUIV = 33300.0
J_PER_WH = 3600.0
KPH_PER_M_PER_S = 3.6
RPM_PER_RAD_PER_S = 60.0 / (2.0 * math.pi)


def mph_to_m_per_s(mph: float) -> float:
    return mph * M_PER_S_PER_MPH
