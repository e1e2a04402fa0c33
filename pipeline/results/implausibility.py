"""The implausibility of readings item 22: univariate per observation with the emulator's
variance beside the seeds', the observation's and the discrepancy's; multivariate over each
robot's pair of paths with a correlated discrepancy (rho); the screening of candidates, the
region's fraction with its interval, and the maximin design among the kept.

Shapes: q candidates (or points), k observations, d inputs; ``pairs`` lists each robot's
two observation indices (circle, square). Variances in mm^2, means in mm.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2, qmc

from madqn import history_match as hm

CUT = hm.CUT  # the univariate cut, item 21's three sigma
JOINT_QUANTILE = 0.995
JOINT_CUT = float(chi2.ppf(JOINT_QUANTILE, 2))  # 10.60: the pair's cut, 2 degrees of freedom
RHOS = (0.0, 0.5, 0.9)
N_CANDIDATES = 2 ** 17  # 131,072 >= 100,000 a wave
MIN_CANDIDATES = 100_000
MAX_DRAWN = 2 ** 24
SUBSETS = 200  # random subsets the design's maximin chooses among
SEED_BASE = 100  # the candidates of wave w are seeded SEED_BASE + w (then + 1000 per batch)
EM_SMALL = 0.1  # stop: var_em under this fraction of the other variances
SHRINK_STOP = 0.9  # stop: a wave keeps more than this fraction of the previous region
NARROW, PIN = 0.8, 0.5  # the kept candidates' 95 % interval against the prior range


@dataclass(frozen=True)
class SeedModel:
    """One run's spread at a point without seeds (item 22): ``cv2`` (k,) the mean over runs
    of ``s^2 / m^2`` per observation, ``corr`` (len(pairs),) each pair's pooled correlation
    over seeds."""

    cv2: np.ndarray
    corr: np.ndarray


def seed_model(rms: Sequence[np.ndarray], pairs: Sequence[tuple[int, int]]) -> SeedModel:
    """Pool the runs' seeds: ``rms[j]`` (p, n) the per-seed RMS of observation j."""
    rel = [(r - r.mean(axis=1, keepdims=True)) / r.mean(axis=1, keepdims=True) for r in rms]
    cv2 = np.array([np.mean(np.var(r, axis=1, ddof=1)) for r in rel])
    corr = np.array([np.sum(rel[a] * rel[b]) / np.sqrt(np.sum(rel[a] ** 2) * np.sum(rel[b] ** 2))
                     for a, b in pairs])
    return SeedModel(cv2, corr)


def pair_cov(sd_a: np.ndarray, sd_b: np.ndarray, corr: float) -> np.ndarray:
    """Covariances (q, 2, 2) of two sds (q,) with correlation ``corr``."""
    sd_a, sd_b = np.broadcast_arrays(np.asarray(sd_a, float), np.asarray(sd_b, float))
    out = np.empty(sd_a.shape + (2, 2))
    out[..., 0, 0], out[..., 1, 1] = sd_a ** 2, sd_b ** 2
    out[..., 0, 1] = out[..., 1, 0] = corr * sd_a * sd_b
    return out


def quad2(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``r' V^-1 r`` (q,) for residuals r (q, 2) and covariances V (q, 2, 2), in closed form."""
    a, b, c = v[..., 0, 0], v[..., 0, 1], v[..., 1, 1]
    det = a * c - b * b
    return (c * r[..., 0] ** 2 - 2 * b * r[..., 0] * r[..., 1] + a * r[..., 1] ** 2) / det


def quad2_box(d: np.ndarray, half: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum and maximum of ``r' V^-1 r`` over ``r`` in the box ``d +- half`` (q, 2): the
    maximum at a corner (a convex function on a box), the minimum 0 when the box holds the
    origin, else on an edge (each edge's 1-D minimum, clipped)."""
    lo, hi = d - half, d + half
    a, b, c = v[..., 0, 0], v[..., 0, 1], v[..., 1, 1]
    corners = [np.stack([x0, x1], axis=-1) for x0 in (lo[:, 0], hi[:, 0])
               for x1 in (lo[:, 1], hi[:, 1])]
    q_max = np.max([quad2(r, v) for r in corners], axis=0)
    # V^-1 = [[c, -b], [-b, a]] / det: for fixed r0 the minimum over r1 is at r1 = b r0 / a
    edges = []
    for r0 in (lo[:, 0], hi[:, 0]):
        edges.append(np.stack([r0, np.clip(b * r0 / a, lo[:, 1], hi[:, 1])], axis=-1))
    for r1 in (lo[:, 1], hi[:, 1]):
        edges.append(np.stack([np.clip(b * r1 / c, lo[:, 0], hi[:, 0]), r1], axis=-1))
    q_min = np.min([quad2(r, v) for r in edges], axis=0)
    inside = np.all((lo <= 0) & (hi >= 0), axis=-1)
    return np.where(inside, 0.0, q_min), q_max


@dataclass
class Screen:
    """The screening of q candidates: ``i_obs`` (q, k), ``joint`` {rho: (q, pairs)}, the
    pass masks under the rule {rho: (q,)}, ``kept`` (q,) (passing at one rho at least),
    and the interval's masks ``kept_lo``/``kept_hi`` (q,) (every / some emulator output
    within +-2 sd passing, the emulator's variance out of the denominators), also per rho
    (``passes_lo``, ``passes_hi``)."""

    i_obs: np.ndarray
    joint: dict[float, np.ndarray]
    passes: dict[float, np.ndarray]
    passes_lo: dict[float, np.ndarray]
    passes_hi: dict[float, np.ndarray]
    kept: np.ndarray
    kept_lo: np.ndarray
    kept_hi: np.ndarray
    var_ratio: np.ndarray  # (q, k): var_em / (s^2 + var_obs + var_disc)


def screen(z: np.ndarray, mean_mm: np.ndarray, var_em: np.ndarray, seeds: SeedModel,
           var_obs: np.ndarray, var_disc: np.ndarray, pairs: Sequence[tuple[int, int]],
           use: np.ndarray | None = None, rhos: Sequence[float] = RHOS) -> Screen:
    """Item 22's implausibility at q candidates from the emulators' mean and variance
    (q, k) in mm, mm^2. ``use`` (k,) marks the observations whose emulator was accepted
    (the others rule out nothing; a pair with one not accepted is not judged jointly)."""
    z, var_obs, var_disc = (np.asarray(a, float) for a in (z, var_obs, var_disc))
    use = np.ones(len(z), bool) if use is None else np.asarray(use, bool)
    s2 = seeds.cv2 * mean_mm ** 2
    other = s2 + var_obs + var_disc
    resid = z - mean_mm
    i_obs = np.abs(resid) / np.sqrt(other + var_em)
    half = 2.0 * np.sqrt(var_em)
    dev = np.abs(resid)
    uni_ok = np.all((i_obs <= CUT) | ~use, axis=1)
    uni_lo = np.all(((dev + half) / np.sqrt(other) <= CUT) | ~use, axis=1)
    uni_hi = np.all((np.maximum(dev - half, 0) / np.sqrt(other) <= CUT) | ~use, axis=1)
    joint, passes, passes_lo, passes_hi = {}, {}, {}, {}
    sd_disc = np.sqrt(var_disc)
    for rho in rhos:
        cols, ok, ok_lo, ok_hi = [], uni_ok.copy(), uni_lo.copy(), uni_hi.copy()
        for p, (a, b) in enumerate(pairs):
            v_other = (pair_cov(np.sqrt(s2[:, a]), np.sqrt(s2[:, b]), seeds.corr[p])
                       + pair_cov(np.sqrt(var_obs[a]), np.sqrt(var_obs[b]), 0.0)
                       + pair_cov(sd_disc[a], sd_disc[b], rho))
            v_em = pair_cov(np.sqrt(var_em[:, a]), np.sqrt(var_em[:, b]), 0.0)
            r = resid[:, [a, b]]
            m = quad2(r, v_other + v_em)
            cols.append(m)
            if use[a] and use[b]:
                m_min, m_max = quad2_box(r, half[:, [a, b]], v_other)
                ok &= m <= JOINT_CUT
                ok_lo &= m_max <= JOINT_CUT
                ok_hi &= m_min <= JOINT_CUT
        joint[rho] = np.column_stack(cols) if cols else np.empty((len(z), 0))
        passes[rho], passes_lo[rho], passes_hi[rho] = ok, ok_lo, ok_hi

    def union(masks: dict[float, np.ndarray]) -> np.ndarray:
        return np.any(np.column_stack(list(masks.values())), axis=1)

    return Screen(i_obs, joint, passes, passes_lo, passes_hi, union(passes),
                  union(passes_lo), union(passes_hi), var_em / other)


def run_implausibility(z: np.ndarray, rms: Sequence[np.ndarray], var_obs: np.ndarray,
                       var_disc: np.ndarray, pairs: Sequence[tuple[int, int]],
                       rhos: Sequence[float] = RHOS) -> tuple[np.ndarray, dict, dict]:
    """Item 22's measures at simulator runs from their own seeds: ``rms[j]`` (p, n). Returns
    the univariate I (p, k) (item 21's), the joint M {rho: (p, pairs)} with the seeds'
    covariance times (1 + 1/n), and the pass masks {rho: (p,)}."""
    n = rms[0].shape[1]
    mean = np.column_stack([r.mean(axis=1) for r in rms])
    var = np.column_stack([r.var(axis=1, ddof=1) for r in rms])
    i_obs = hm.implausibility(z, mean, var, n, var_obs, var_disc)
    uni_ok = np.all(i_obs <= CUT, axis=1)
    joint, passes = {}, {}
    for rho in rhos:
        cols, ok = [], uni_ok.copy()
        for a, b in pairs:
            dev_a = rms[a] - rms[a].mean(axis=1, keepdims=True)
            dev_b = rms[b] - rms[b].mean(axis=1, keepdims=True)
            v = pair_cov(np.sqrt(var[:, a]), np.sqrt(var[:, b]), 0.0)
            v[:, 0, 1] = v[:, 1, 0] = np.sum(dev_a * dev_b, axis=1) / (n - 1)
            v = v * (1 + 1 / n)
            v = v + pair_cov(np.sqrt(var_obs[a]), np.sqrt(var_obs[b]), 0.0)
            v = v + pair_cov(np.sqrt(var_disc[a]), np.sqrt(var_disc[b]), rho)
            m = quad2(np.asarray(z)[[a, b]] - mean[:, [a, b]], v)
            cols.append(m)
            ok &= m <= JOINT_CUT
        joint[rho], passes[rho] = np.column_stack(cols), ok
    return i_obs, joint, passes


def candidates(d: int, wave: int, in_region: Callable[[np.ndarray], np.ndarray] | None = None,
               n_min: int = MIN_CANDIDATES, max_drawn: int = MAX_DRAWN
               ) -> tuple[np.ndarray, int]:
    """Wave ``wave``'s candidates (unit, (q, d)) and how many prior points were drawn for
    them: batches of 2^17 scrambled Sobol points over the prior, kept where ``in_region``
    (the earlier waves' kept set; None: all), until ``n_min`` are kept or ``max_drawn``
    drawn. Deterministic: batch b of wave w is seeded SEED_BASE + w + 1000 b."""
    got, drawn, b = [], 0, 0
    while True:
        pts = qmc.Sobol(d, scramble=True, seed=SEED_BASE + wave + 1000 * b).random_base2(17)
        drawn += len(pts)
        got.append(pts if in_region is None else pts[np.asarray(in_region(pts), bool)])
        b += 1
        if sum(len(g) for g in got) >= n_min or drawn >= max_drawn:
            return np.concatenate(got), drawn


def min_gap(unit: np.ndarray) -> float:
    """The smallest distance between two of the points ``unit`` (p, d)."""
    sq = np.sum(unit ** 2, axis=1)
    d2 = sq[:, None] + sq[None] - 2 * unit @ unit.T
    return float(np.sqrt(max(d2[np.triu_indices(len(unit), 1)].min(), 0.0)))


def spread_design(unit: np.ndarray, kept: np.ndarray, n_points: int = 100, wave: int = 1,
                  tries: int = SUBSETS) -> np.ndarray:
    """Indices (into ``unit``) of ``n_points`` kept candidates spread over them: of
    ``tries`` random subsets (seeded SEED_BASE + wave), the one whose smallest gap is the
    largest (maximin over subsets: uniform over the region as a random draw is, without
    its clumps); all kept when fewer."""
    idx = np.flatnonzero(np.asarray(kept, bool))
    if len(idx) <= n_points:
        return idx
    rng = np.random.default_rng(SEED_BASE + wave)
    best, best_gap = idx[:0], -1.0
    for _ in range(tries):
        pick = np.sort(rng.choice(idx, n_points, replace=False))
        gap = min_gap(unit[pick])
        if gap > best_gap:
            best, best_gap = pick, gap
    return best


def interval_span(unit: np.ndarray) -> np.ndarray:
    """Per input (d,), the span of the central 95 % interval of ``unit`` (q, d), as a
    fraction of the prior range (NaN when empty)."""
    if not len(unit):
        return np.full(unit.shape[1], np.nan)
    lo, hi = np.percentile(unit, [2.5, 97.5], axis=0)
    return hi - lo


def reads(span: float) -> str:
    """Item 22's word for an input whose kept 95 % interval spans ``span`` of its range."""
    if not np.isfinite(span):
        return "-"
    return "pinned" if span < PIN else "narrowed" if span < NARROW else "free"


def stop_reason(wave: int, kept_frac: float, var_ratio_kept: np.ndarray, max_waves: int = 5,
                shrink_stop: float = SHRINK_STOP) -> str:
    """Item 22's stop rule after ``wave`` ('' to go on): ``kept_frac`` the fraction of the
    wave's candidates kept (of the previous region), ``var_ratio_kept`` (q_kept, k);
    ``shrink_stop`` the rule's 0.9 (a test sets 1 to run a second wave)."""
    if kept_frac == 0:
        return f"wave {wave}: no candidate is kept"
    med = np.median(var_ratio_kept, axis=0)
    if np.all(med < EM_SMALL):
        return (f"wave {wave}: the emulators' variance is small (median var_em / other "
                f"variances {med.max():.3g} < {EM_SMALL})")
    if kept_frac > shrink_stop:
        return (f"wave {wave} kept {kept_frac:.0%} of the previous region (over "
                f"{shrink_stop:.0%})")
    if wave >= max_waves:
        return f"wave {wave} is the last ({max_waves} waves)"
    return ""
