"""The verdict rule of a reported number (docs/readings.md item 11) on synthetic seeds."""

import math

import numpy as np
import pytest
from scipy import stats

from pipeline.results.verdict import band_verdict, judge_ratio, prediction_interval, t_interval


def seeds_at(ratio: float, spread: float, n: int = 5) -> np.ndarray:
    """Per-seed values around ``ratio`` x a reported 1.0, log-spread ``spread``."""
    z = np.linspace(-1, 1, n)
    return ratio * np.exp(spread * z)


@pytest.mark.parametrize("ratio, spread, want", [
    (1.0, 0.02, "reproduced"),
    (1.1, 0.02, "reproduced"),
    (1.6, 0.02, "deviates"),
    (0.6, 0.02, "deviates"),
    (3.0, 0.02, "contradicted"),
    (0.3, 0.02, "contradicted"),
    (1.25, 0.02, "inconclusive"),  # straddles the edge of the inner band
    (2.0, 0.02, "inconclusive"),  # straddles the factor of two
    (1.0, 0.6, "inconclusive"),  # too wide to say
])
def test_each_category(ratio, spread, want):
    assert judge_ratio(seeds_at(ratio, spread), 1.0).verdict == want


def test_the_interval_is_students_t_of_the_log_ratio():
    x = np.array([0.9, 1.2, 1.05])
    lo, hi = t_interval(np.log(x / 1.1))
    half = stats.t.ppf(0.975, 2) * np.log(x / 1.1).std(ddof=1) / math.sqrt(3)
    assert (lo, hi) == pytest.approx((np.log(x / 1.1).mean() - half,
                                      np.log(x / 1.1).mean() + half))
    v = judge_ratio(x, 1.1)
    assert (v.ratio_low, v.ratio_high) == pytest.approx((math.exp(lo), math.exp(hi)))


def test_prediction_interval_is_wider_and_says_whether_the_single_run_fits():
    x = seeds_at(1.0, 0.05)
    assert np.subtract(*prediction_interval(x)[::-1]) > np.subtract(*t_interval(x)[::-1])
    assert judge_ratio(x, 1.0).reported_in_pi is True
    assert judge_ratio(x, 2.0).reported_in_pi is False


def test_no_verdict_without_a_ratio_or_a_spread():
    assert judge_ratio(np.array([1.0, 1.1]), 0.0).verdict == "-"
    assert judge_ratio(np.array([1.0]), 1.0).verdict == "-"
    assert judge_ratio(np.array([1.0, np.nan]), 1.0).verdict == "-"
    assert judge_ratio(np.array([1.0, 1.1]), None).reported_in_pi is None


def test_bands_edges():
    assert band_verdict(0.8, 1.25) == "reproduced"
    assert band_verdict(1.3, 1.9) == "deviates"
    assert band_verdict(2.1, 5.0) == "contradicted"
    assert band_verdict(1.2, 1.3) == "inconclusive"


def test_a_margin_holds_contradicts_or_is_inconclusive():
    from pipeline.results.verdict import judge_margin

    assert judge_margin(np.array([0.2, 0.25, 0.3])).verdict == "holds"
    assert judge_margin(np.array([-0.2, -0.25, -0.3])).verdict == "contradicted"
    assert judge_margin(np.array([0.2, -0.1, 0.3])).verdict == "inconclusive"
    assert judge_margin(np.array([0.2])).verdict == "-"


def test_paired_margin_matches_seeds_and_takes_thresholds():
    import pandas as pd

    from pipeline.results.verdict import paired_margin

    a = pd.Series([1.0, 2.0, 3.0], index=[0, 1, 2])
    b = pd.Series([3.5, 1.5], index=[2, 0])
    assert sorted(paired_margin(a, b)) == [0.5, 0.5]
    assert list(paired_margin(a, 4.0)) == [3.0, 2.0, 1.0]
