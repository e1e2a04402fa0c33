"""Metrics against hand-computed values."""

import numpy as np
import pytest

from madqn import metrics


def test_rms_max_success():
    e = np.array([3.0, -4.0, 0.0, 0.1])
    assert metrics.rms(e) == pytest.approx(np.sqrt((9 + 16 + 0 + 0.01) / 4))
    assert metrics.max_error(e) == 4.0
    assert metrics.success_rate([0.1, 0.2, 0.35, 0.5], 0.35) == 0.5


def test_rolling_mean_trailing_window():
    out = metrics.rolling_mean([1, 2, 3, 4, 5], window=2)
    np.testing.assert_allclose(out, [1.0, 1.5, 2.5, 3.5, 4.5])
    np.testing.assert_allclose(metrics.rolling_mean([2, 4], window=10), [2.0, 3.0])


def test_iqm_drops_the_tails():
    assert metrics.iqm([0, 1, 2, 3, 4, 5, 6, 100]) == pytest.approx(3.5)  # mean of 2..5
    assert metrics.iqm([5.0]) == 5.0
    # n = 6: middle half is ranks [1.5, 4.5): half of 1, all of 2 and 3, half of 4
    assert metrics.iqm([0, 1, 2, 3, 4, 50]) == pytest.approx((0.5 * 1 + 2 + 3 + 0.5 * 4) / 3)


def test_bootstrap_ci_seeded_and_covers_the_mean():
    v = np.random.default_rng(1).normal(2.0, 1.0, 200)
    lo, hi = metrics.bootstrap_ci(v, seed=3)
    assert (lo, hi) == metrics.bootstrap_ci(v, seed=3)
    assert lo < v.mean() < hi
    assert hi - lo == pytest.approx(2 * 1.96 / np.sqrt(200), rel=0.2)


def test_bad_input_raises():
    with pytest.raises(ValueError):
        metrics.rms([])
    with pytest.raises(ValueError):
        metrics.max_error([np.nan])
    with pytest.raises(ValueError):
        metrics.rolling_mean([1.0], window=0)
    with pytest.raises(ValueError):
        metrics.bootstrap_ci([1.0], confidence=1.5)
