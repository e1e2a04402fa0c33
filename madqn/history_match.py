"""History matching (Vernon, Goldstein and Bower 2010; Andrianakis et al. 2015).

Waves of space-filling designs over the inputs' ranges, an implausibility per
observation, the three-sigma cut, refocusing on the region left, the stop rule, maximin
members and the split rule for a verdict that depends on the member (docs/readings.md
item 21). Pure numpy/scipy: the simulator is the caller's. Points are kept in unit
coordinates (each input's range mapped to [0, 1], on a log scale where it says so).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

CUT = 3.0  # Pukelsheim's three-sigma rule
KEEP_STOP = 0.9  # stop when a wave keeps more than this fraction of its points
MAX_WAVES = 5


@dataclass(frozen=True)
class Input:
    """One input of the match: its range ``[low, high]`` in ``unit``; ``log`` samples it on a
    log scale (a range spanning a decade or more)."""

    name: str
    low: float
    high: float
    log: bool = False
    unit: str = "-"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"input {self.name}: need finite low < high, got "
                             f"[{self.low}, {self.high}]")
        if self.log and self.low <= 0:
            raise ValueError(f"input {self.name}: a log-scale range needs low > 0, got "
                             f"{self.low}")

    def scale(self, u: np.ndarray) -> np.ndarray:
        """Values (unit) of unit coordinates ``u`` in [0, 1]."""
        if self.log:
            return np.exp(np.log(self.low) + u * (np.log(self.high) - np.log(self.low)))
        return self.low + u * (self.high - self.low)

    def unscale(self, x: np.ndarray) -> np.ndarray:
        """Unit coordinates of values ``x``."""
        x = np.asarray(x, dtype=float)
        if self.log:
            return (np.log(x) - np.log(self.low)) / (np.log(self.high) - np.log(self.low))
        return (x - self.low) / (self.high - self.low)


def to_values(inputs: Sequence[Input], unit: np.ndarray) -> np.ndarray:
    """Physical values ``(n, d)`` of unit points ``(n, d)``."""
    unit = np.atleast_2d(unit)
    return np.column_stack([inp.scale(unit[:, j]) for j, inp in enumerate(inputs)])


def implausibility(z: np.ndarray, mean: np.ndarray, var: np.ndarray, n: int,
                   var_obs: np.ndarray, var_disc: np.ndarray) -> np.ndarray:
    """``I = |z - m| / sqrt(s^2 (1 + 1/n) + var_obs + var_disc)`` per point and observation.

    z (k,): the observations; mean, var (p, k): the simulator's mean and variance over a
    point's ``n`` seeds; var_obs, var_disc (k,): the observation's and the discrepancy's
    variances (the observations' units squared). Returns (p, k).
    """
    if n < 2:
        raise ValueError(f"the implausibility needs at least 2 seeds per point, got {n}")
    denom = np.asarray(var) * (1.0 + 1.0 / n) + np.asarray(var_obs) + np.asarray(var_disc)
    return np.abs(np.asarray(z) - np.asarray(mean)) / np.sqrt(denom)


def not_implausible(i_obs: np.ndarray, cut: float = CUT) -> np.ndarray:
    """Points (p,) whose largest implausibility over the observations is at most ``cut``."""
    return np.nanmax(np.atleast_2d(i_obs), axis=1) <= cut


def design(n: int, d: int, seed: int, box: np.ndarray | None = None,
           method: str = "sobol") -> np.ndarray:
    """``n`` space-filling unit points ``(n, d)`` inside ``box`` ((2, d) lower and upper
    unit corners; default the whole cube): scrambled Sobol or Latin hypercube."""
    if n < 1:
        raise ValueError(f"a wave needs at least 1 point, got {n}")
    if method == "sobol":
        sampler = qmc.Sobol(d, scramble=True, seed=seed)
        m = int(np.ceil(np.log2(n)))
        pts = sampler.random_base2(m)[:n]  # the first n of a balanced 2^m set
    elif method == "lhs":
        pts = qmc.LatinHypercube(d, seed=seed).random(n)
    else:
        raise ValueError(f"unknown design method {method!r}; valid: sobol, lhs")
    lo, hi = (np.zeros(d), np.ones(d)) if box is None else np.asarray(box, dtype=float)
    return lo + pts * (hi - lo)


def refocus(unit: np.ndarray, keep: np.ndarray, box: np.ndarray | None = None
            ) -> np.ndarray | None:
    """The region a wave left (2, d): per input, the range of its points not implausible
    widened on each side by ``(max - min) / (k - 1)`` for ``k`` kept points (the unbiased
    estimate of a uniform's endpoints from its sample range: the kept points' own range
    falls short of the region's by about two such gaps), clipped to ``box``, the box the
    wave was drawn in (default the unit cube); that whole box when one point is kept, None
    when none is."""
    unit = np.atleast_2d(unit)
    kept = unit[np.asarray(keep, bool)]
    lo, hi = ((np.zeros(unit.shape[1]), np.ones(unit.shape[1])) if box is None
              else np.asarray(box, dtype=float))
    if not len(kept):
        return None
    if len(kept) == 1:
        return np.stack([lo, hi])
    k_lo, k_hi = kept.min(axis=0), kept.max(axis=0)
    pad = (k_hi - k_lo) / (len(kept) - 1)
    return np.stack([np.maximum(lo, k_lo - pad), np.minimum(hi, k_hi + pad)])


def box_volume(box: np.ndarray | None) -> float:
    """The fraction of the prior's unit cube inside ``box``."""
    return 0.0 if box is None else float(np.prod(box[1] - box[0]))


def stop_reason(wave: int, keep: np.ndarray, max_waves: int = MAX_WAVES,
                keep_stop: float = KEEP_STOP) -> str:
    """Why the match stops after ``wave`` (1-based) with its points' ``keep`` mask ('' to go
    on): nothing left, the wave kept over ``keep_stop`` of its region, or the last wave."""
    keep = np.asarray(keep, bool)
    frac = float(keep.mean()) if len(keep) else 0.0
    if not keep.any():
        return f"wave {wave}: no point is not implausible"
    if frac > keep_stop:
        return (f"wave {wave} kept {frac:.0%} of the region the previous wave left "
                f"(over {keep_stop:.0%})")
    if wave >= max_waves:
        return f"wave {wave} is the last ({max_waves} waves)"
    return ""


def maximin(unit: np.ndarray, k: int) -> np.ndarray:
    """Indices of ``k`` points spread over ``unit`` (p, d): greedy farthest-point selection
    (each next point the one farthest from those chosen), from the point nearest the
    centroid. All indices when ``p <= k``; deterministic."""
    unit = np.atleast_2d(np.asarray(unit, dtype=float))
    p = len(unit)
    if k < 1:
        raise ValueError(f"need at least 1 member, got {k}")
    if p <= k:
        return np.arange(p)
    chosen = [int(np.argmin(np.linalg.norm(unit - unit.mean(axis=0), axis=1)))]
    dist = np.linalg.norm(unit - unit[chosen[0]], axis=1)
    while len(chosen) < k:
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(unit - unit[nxt], axis=1))
    return np.array(chosen)


@dataclass(frozen=True)
class Split:
    """The single-threshold stump that best separates two verdicts over the members:
    members with ``name <= threshold`` get ``below``, the others ``above``."""

    name: str
    threshold: float
    below: str
    above: str
    correct: int
    total: int

    def __str__(self) -> str:
        return (f"{self.name} <= {self.threshold:.4g}: {self.below}, above: {self.above} "
                f"({self.correct}/{self.total} members)")


def split(names: Sequence[str], values: np.ndarray, unit: np.ndarray,
          verdicts: Sequence[str]) -> Split | None:
    """The input and threshold that best separate ``holds`` from ``contradicted`` over the
    members (where one is absent, the present one from ``inconclusive``); None when fewer
    than two verdicts differ.

    values, unit (m, d): the members' inputs in their units and in unit coordinates.
    The stump separating most members wins, ties to the widest gap in unit coordinates
    around its threshold, then the input's order.
    """
    verdicts = np.asarray(verdicts, dtype=object)
    present = set(verdicts)
    pair = (("holds", "contradicted") if {"holds", "contradicted"} <= present else
            tuple(v for v in ("holds", "contradicted") if v in present) + ("inconclusive",))
    if len(pair) != 2 or not set(pair) <= present:
        return None
    use = np.isin(verdicts, pair)
    y, vals, uni = verdicts[use], np.asarray(values, float)[use], np.asarray(unit, float)[use]
    best: tuple | None = None
    for j, name in enumerate(names):
        order = np.argsort(vals[:, j], kind="stable")
        xs, us, ys = vals[order, j], uni[order, j], y[order]
        for i in range(len(xs) - 1):
            if xs[i] == xs[i + 1]:
                continue
            for below, above in (pair, pair[::-1]):
                correct = int((ys[:i + 1] == below).sum() + (ys[i + 1:] == above).sum())
                score = (correct, us[i + 1] - us[i], -j)
                if best is None or score > best[0]:
                    thr = 0.5 * (xs[i] + xs[i + 1])
                    best = (score, Split(name, float(thr), below, above, correct, len(ys)))
    return None if best is None else best[1]


@dataclass
class Wave:
    """One wave: its unit points (p, d), the simulator's mean and variance (p, k) over
    ``n`` seeds, the implausibility (p, k), the not-implausible mask (p,), the box it was
    drawn in and the stop reason after it ('' to go on)."""

    number: int
    box: np.ndarray
    unit: np.ndarray
    mean: np.ndarray
    var: np.ndarray
    i_obs: np.ndarray
    keep: np.ndarray
    stop: str


def next_box(history: Sequence[Wave], d: int) -> np.ndarray | None:
    """The box ``(2, d)`` the wave after ``history`` is drawn in: the unit cube first, then
    the region the last wave left, :func:`refocus` (None once stopped)."""
    if not history:
        return np.stack([np.zeros(d), np.ones(d)])
    last = history[-1]
    return None if last.stop else refocus(last.unit, last.keep, last.box)


def waves(evaluate, d: int, z: np.ndarray, var_obs: np.ndarray, var_disc: np.ndarray,
          n_points: int, n_seeds: int, seed: int = 0, max_waves: int = MAX_WAVES,
          keep_stop: float = KEEP_STOP, method: str = "sobol",
          until: int | None = None) -> list[Wave]:
    """Run the match's waves (readings item 21) to its stop rule, or through wave ``until``.

    evaluate(wave, unit (p, d)) -> (mean, var), each (p, k): the simulator over
    ``n_seeds`` seeds at each point. Wave w's design is seeded ``seed + w`` and drawn in
    :func:`next_box`.
    """
    out: list[Wave] = []
    last = max_waves if until is None else min(until, max_waves)
    for w in range(1, last + 1):
        box = next_box(out, d)
        if box is None:
            break
        unit = design(n_points, d, seed + w, box, method)
        mean, var = (np.asarray(a, dtype=float) for a in evaluate(w, unit))
        i_obs = implausibility(z, mean, var, n_seeds, var_obs, var_disc)
        keep = not_implausible(i_obs)
        out.append(Wave(w, box, unit, mean, var, i_obs, keep,
                        stop_reason(w, keep, max_waves, keep_stop)))
    return out


def unreached(z: np.ndarray, mean: np.ndarray, i_obs: np.ndarray,
              names: Sequence[str]) -> list[str]:
    """For a match with no consistent point: per observation, the closest any point came
    (smallest I, its mean against z), in words."""
    out = []
    for j, name in enumerate(names):
        best = int(np.nanargmin(i_obs[:, j]))
        out.append(f"{name}: smallest I {i_obs[best, j]:.2f} (simulated {mean[best, j]:.3g} "
                   f"against {z[j]:.3g}, {mean[best, j] - z[j]:+.3g})")
    return out
