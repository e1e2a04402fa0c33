"""Nitinol notched tube: section, hysteresis, limits."""

import numpy as np
import pytest

from madqn.robot.notched import NitinolPlant, notch_section


def test_half_tube_section_matches_closed_form():
    area, ybar, inertia = notch_section(2.2, 1.8, 1.1)  # cut to the axis: half annulus
    ro, ri = 1.1, 0.9
    assert area == pytest.approx(np.pi * (ro**2 - ri**2) / 2)
    assert ybar == pytest.approx(4 * (ro**3 - ri**3) / (3 * np.pi * (ro**2 - ri**2)))
    assert inertia == pytest.approx(np.pi * (ro**4 - ri**4) / 8 - area * ybar**2)


def test_loading_and_unloading_differ():
    pl = NitinolPlant(noise_mm=0.0)
    pl.reset(seed=0)
    up = {}
    for k in range(1, 13):
        up[k] = pl.step(np.array([0.1, 0.0])).true_tip_mm
    for _ in range(6):
        down = pl.step(np.array([-0.1, 0.0])).true_tip_mm
    assert np.allclose(pl.q_mm, [0.6, 0.0])
    assert np.linalg.norm(down - up[6]) > 0.05


def test_nitinol_bad_input_and_determinism():
    a, b = NitinolPlant(), NitinolPlant()
    oa = [a.reset(seed=3).tip_mm] + [a.step(np.array([0.05, 0.02])).tip_mm for _ in range(5)]
    ob = [b.reset(seed=3).tip_mm] + [b.step(np.array([0.05, 0.02])).tip_mm for _ in range(5)]
    assert np.array_equal(np.array(oa), np.array(ob))
    obs = a.step(np.array([np.nan, 0.0]))
    assert obs.refused and np.all(np.isfinite(obs.tip_mm))
    obs = a.step(np.array([1e6, 1e6]))
    assert obs.clamped and np.all(np.isfinite(obs.tip_mm))
