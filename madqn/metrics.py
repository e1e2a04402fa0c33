"""Error metrics and a seeded bootstrap, numpy only.

Errors are Euclidean tip errors in mm, one per control step (or per episode).
"""

from __future__ import annotations

import numpy as np


def _errors(error_mm) -> np.ndarray:
    e = np.asarray(error_mm, dtype=float).ravel()
    if e.size == 0:
        raise ValueError("need at least one error value")
    if not np.all(np.isfinite(e)):
        raise ValueError("errors must be finite")
    return e


def rms(error_mm) -> float:
    """Root mean square of the errors, mm."""
    e = _errors(error_mm)
    return float(np.sqrt(np.mean(e**2)))


def max_error(error_mm) -> float:
    """Largest absolute error, mm."""
    return float(np.max(np.abs(_errors(error_mm))))


def success_rate(error_mm, threshold_mm: float = 0.35) -> float:
    """Fraction of values strictly below ``threshold_mm``."""
    if not threshold_mm > 0:
        raise ValueError(f"threshold_mm must be positive, got {threshold_mm!r}")
    return float(np.mean(_errors(error_mm) < threshold_mm))


def rolling_mean(values, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` values (shorter at the start), same length."""
    v = _errors(values)
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    c = np.concatenate([[0.0], np.cumsum(v)])
    idx = np.arange(1, v.size + 1)
    lo = np.maximum(idx - window, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def iqm(values) -> float:
    """Interquartile mean: the mean of the middle 50 % (values between the quartiles).

    Uses the sorted values with ranks in ``[n/4, 3n/4)``, weighting the boundary values
    fractionally so the result is exact for any ``n``.
    """
    v = np.sort(_errors(values))
    n = v.size
    lo, hi = n / 4.0, 3.0 * n / 4.0
    ranks = np.arange(n)
    # overlap of each value's unit interval [i, i+1) with [lo, hi)
    w = np.clip(np.minimum(ranks + 1, hi) - np.maximum(ranks, lo), 0.0, 1.0)
    return float(np.sum(w * v) / np.sum(w))


def bootstrap_ci(values, confidence: float = 0.95, n_resamples: int = 10_000,
                 seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of the mean, ``(low, high)``.

    Resamples with replacement from ``numpy.random.default_rng(seed)``.
    """
    v = _errors(values)
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    if n_resamples < 1:
        raise ValueError("n_resamples must be >= 1")
    rng = np.random.default_rng(seed)
    means = v[rng.integers(0, v.size, size=(n_resamples, v.size))].mean(axis=1)
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(means, [alpha, 1.0 - alpha])
    return float(low), float(high)
