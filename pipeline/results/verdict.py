"""A reported number judged with its uncertainty over seeds (docs/readings.md item 11).

Seeds are the replication unit. The per-seed log ratio ``log(x_i / reported)`` gets a
two-sided 95 % Student t-interval; the verdict is where that interval lies against two
bands, ``[0.8, 1.25]`` (reproduced) and ``[0.5, 2]`` (within a factor of two). A straddled
edge is inconclusive, never a pass. The paper's values are single runs, so whether the
reported value lies inside the 95 % prediction interval of one new seed is said beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

LEVEL = 0.95  # two-sided coverage of every interval here
CLOSE = (0.8, 1.25)  # ratios read as "reproduced"
FACTOR_TWO = (0.5, 2.0)  # ratios within a factor of two
VERDICTS = ("reproduced", "deviates", "contradicted", "inconclusive")
NO_VERDICT = "-"


@dataclass(frozen=True)
class RatioVerdict:
    """The verdict of one reproduced number; ``ratio_low``/``ratio_high``: the t-interval
    of the log ratio taken back to ratios; ``reported_in_pi``: the reported value lies in
    the prediction interval of one seed (None without a verdict)."""

    verdict: str
    ratio_low: float
    ratio_high: float
    reported_in_pi: bool | None


def t_interval(values: np.ndarray, level: float = LEVEL) -> tuple[float, float]:
    """Two-sided Student t-interval of the mean of ``values`` (n >= 2)."""
    x = np.asarray(values, dtype=float)
    n = x.size
    if n < 2:
        raise ValueError(f"a t-interval needs at least 2 values, got {n}")
    half = stats.t.ppf(0.5 + level / 2, n - 1) * x.std(ddof=1) / math.sqrt(n)
    return float(x.mean() - half), float(x.mean() + half)


def prediction_interval(values: np.ndarray, level: float = LEVEL) -> tuple[float, float]:
    """Two-sided interval of one new value drawn like ``values`` (n >= 2)."""
    x = np.asarray(values, dtype=float)
    n = x.size
    if n < 2:
        raise ValueError(f"a prediction interval needs at least 2 values, got {n}")
    half = stats.t.ppf(0.5 + level / 2, n - 1) * x.std(ddof=1) * math.sqrt(1 + 1 / n)
    return float(x.mean() - half), float(x.mean() + half)


def band_verdict(low: float, high: float) -> str:
    """Where the ratio interval ``[low, high]`` lies against the two bands."""
    inner, outer = CLOSE, FACTOR_TWO
    if inner[0] <= low and high <= inner[1]:
        return "reproduced"
    if high < outer[0] or low > outer[1]:
        return "contradicted"
    outside_inner = high < inner[0] or low > inner[1]
    if outside_inner and outer[0] <= low and high <= outer[1]:
        return "deviates"
    return "inconclusive"


def judge_ratio(per_seed: np.ndarray, reported: float | None) -> RatioVerdict:
    """The verdict of per-seed values against one reported value (readings item 11)."""
    x = np.asarray(per_seed, dtype=float)
    x = x[np.isfinite(x)]
    if reported is None or not reported > 0 or x.size < 2 or np.any(x <= 0):
        return RatioVerdict(NO_VERDICT, math.nan, math.nan, None)
    lo, hi = t_interval(np.log(x / reported))
    p_lo, p_hi = prediction_interval(x)
    return RatioVerdict(band_verdict(math.exp(lo), math.exp(hi)), math.exp(lo), math.exp(hi),
                        bool(p_lo <= reported <= p_hi))


# ---------------------------------------------------------------- claims (readings item 12)
CLAIM_VERDICTS = ("holds", "inconclusive", "contradicted")


@dataclass(frozen=True)
class ClaimVerdict:
    """``verdict`` of a claim; ``effect``, ``low``, ``high``: the mean and t-interval of the
    per-seed margin (NaN where the claim is a fraction); ``n``: seeds it rests on."""

    verdict: str
    effect: float = math.nan
    low: float = math.nan
    high: float = math.nan
    n: int = 0


def judge_margin(margin: np.ndarray) -> ClaimVerdict:
    """A claim whose per-seed margin ``margin`` (positive: the claim's direction) must
    exceed 0: the interval above 0 holds, below 0 contradicts, else inconclusive."""
    d = np.asarray(margin, dtype=float)
    d = d[np.isfinite(d)]
    if d.size < 2:
        return ClaimVerdict(NO_VERDICT, float(d.mean()) if d.size else math.nan, n=int(d.size))
    lo, hi = t_interval(d)
    verdict = "holds" if lo > 0 else "contradicted" if hi < 0 else "inconclusive"
    return ClaimVerdict(verdict, float(d.mean()), lo, hi, int(d.size))


def paired_margin(better, worse):
    """``worse_s - better_s`` over the seeds both have (pandas Series indexed by seed, and
    so is the result), or ``threshold - better_s`` when ``worse`` is a number."""
    if np.ndim(worse) == 0 and not hasattr(worse, "index"):
        return float(worse) - better
    joined = better.to_frame("a").join(worse.to_frame("b"), how="inner").dropna()
    return joined["b"] - joined["a"]


def judge_within(values: np.ndarray, low: float, high: float) -> ClaimVerdict:
    """A number that must lie in the band ``[low, high]`` (readings item 15, rule
    ``within``): its per-seed t-interval inside the band holds, wholly outside contradicts,
    else inconclusive; ``effect`` is the mean and ``low``/``high`` the interval."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 2:
        return ClaimVerdict(NO_VERDICT, float(x.mean()) if x.size else math.nan, n=int(x.size))
    lo, hi = t_interval(x)
    return ClaimVerdict(within_verdict(lo, hi, low, high), float(x.mean()), lo, hi, int(x.size))


def within_verdict(lo: float, hi: float, low: float, high: float) -> str:
    """An interval ``[lo, hi]`` against the band ``[low, high]``: inside holds, wholly
    outside contradicts, else inconclusive."""
    if low <= lo and hi <= high:
        return "holds"
    return "contradicted" if hi < low or lo > high else "inconclusive"


def judge_exact(margin: float) -> ClaimVerdict:
    """A deterministic comparison (no seeds, rule ``exact``): holds when ``margin > 0``."""
    if not math.isfinite(margin):
        return ClaimVerdict(NO_VERDICT)
    return ClaimVerdict("holds" if margin > 0 else "contradicted", float(margin), n=0)
