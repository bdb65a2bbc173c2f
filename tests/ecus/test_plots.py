"""The efficiency map behind the conventional plot; ``ecus.plots`` imports matplotlib only when drawing."""

from __future__ import annotations

import dataclasses

import subprocess
import sys

import numpy as np
import pytest

from ecus.plant.engine import wot_torque_nm
from ecus.plots import decimate, efficiency_map
from ecus.units import RPM_PER_RAD_PER_S
from ecus.vehicles import catalog


@pytest.mark.parametrize("name", ["conv-100kw", "conv-100kw-pl"])
def test_map_is_efficiency_below_wot_and_masked_above(name: str) -> None:
    p = catalog.params(name).engine
    speed_rpm, torque_nm, eff = efficiency_map(p, n_speed=40, n_torque=30)
    assert eff.shape == (30, 40)
    wot = np.array([wot_torque_nm(p, s / RPM_PER_RAD_PER_S) for s in speed_rpm])
    above = torque_nm[:, None] > wot[None, :]
    assert above.any() and eff.mask[above].all() and eff.mask[0].all()  # above WOT, and at zero torque
    values = eff.compressed()
    assert len(values) == np.count_nonzero(~above) - len(speed_rpm)
    ceiling = p.peak_eff if p.model == "torque_speed" else 1.0
    assert np.all(values > 0.0) and np.all(values <= ceiling)
    if p.model == "torque_speed":  # the calibration lowers the map; as published it reaches the peak
        assert values.max() < p.peak_eff
        raw = efficiency_map(dataclasses.replace(p, calibration="none"), n_speed=40, n_torque=30)[2]
        assert raw.compressed().max() == pytest.approx(p.peak_eff)


def test_decimate_keeps_at_most_max_points() -> None:
    assert [len(decimate(np.arange(n), 5000)) for n in (10, 5000, 5001, 136_901)] == [10, 5000, 2501, 4890]


def test_import_does_not_load_matplotlib() -> None:
    code = "import sys, ecus.plots; assert 'matplotlib' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_motor_map_is_efficiency_inside_the_envelope_both_ways() -> None:
    from ecus.plant.motor import torque_max_curve_nm
    from ecus.plots import motor_efficiency_map

    p = catalog.params("bev").motor
    speed_rpm, torque_nm, eff = motor_efficiency_map(p, n_speed=40, n_torque=31)
    assert eff.shape == (31, 40) and torque_nm[0] == -p.torque_max_nm and torque_nm[-1] == p.torque_max_nm
    envelope = torque_max_curve_nm(p, speed_rpm / RPM_PER_RAD_PER_S)
    outside = np.abs(torque_nm)[:, None] > envelope[None, :] + 1e-9
    assert outside.any() and eff.mask[outside].all()
    assert eff.mask[15].all() and eff.mask[:, 0].all()  # zero torque, zero speed
    values = eff.compressed()
    assert np.all((values > 0.0) & (values < 1.0)) and values.max() > 0.93


def test_repeat_phases_mark_cd_the_transition_and_cs():
    from ecus.plots import repeat_phases
    assert repeat_phases([12.0, 12.0, 12.0, 12.0, 12.0], 36.05) == ["CD", "CD", "CD", "CD→CS", "CS"]
    assert repeat_phases([12.0, 12.0, 12.0], 24.0) == ["CD", "CD", "CS"]
    assert repeat_phases([12.0, 12.0], 30.0) == ["CD", "CD"]
