"""``hil.cycles``: loading is checked through the CLI (tests/cli/test_bad_input.py); the cut here."""

import numpy as np

from hil.cycles import Cycle, truncate

RAMP = Cycle("ramp", np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 3.0]), np.array([0.0, 0.02, 0.04]))


def test_a_cut_between_samples_ends_at_the_cut_on_the_line_between_them():
    cut = truncate(RAMP, 1.5)
    assert cut.name == "ramp" and cut.duration_s == 1.5
    np.testing.assert_allclose(cut.time_s, [0.0, 1.0, 1.5])
    np.testing.assert_allclose(cut.speed_m_per_s, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(cut.grade, [0.0, 0.02, 0.03])


def test_a_cut_on_a_sample_or_past_the_end_keeps_the_samples_as_they_are():
    for duration_s, n in ((1.0, 2), (2.0, 3), (5.0, 3)):
        cut = truncate(RAMP, duration_s)
        assert cut.time_s.tolist() == RAMP.time_s[:n].tolist()
        assert cut.speed_m_per_s.tolist() == RAMP.speed_m_per_s[:n].tolist()


def test_a_cut_before_the_second_sample_still_has_two():
    cut = truncate(RAMP, 0.01)
    np.testing.assert_allclose(cut.time_s, [0.0, 0.01])
    np.testing.assert_allclose(cut.speed_m_per_s, [0.0, 0.01])
