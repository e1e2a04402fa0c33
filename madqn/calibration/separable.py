"""The parameters that separate from the rest: dropout, delay, tracker noise and backlash.

Each estimator reads one segment-ordered log (:data:`madqn.calibration.excitation.LOG_COLUMNS`)
and refuses, with a :class:`FitError` naming the parameter and the likely cause, a log that
cannot identify it. Units: mm, control steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from numba import njit

TIP = ["tip_x_mm", "tip_y_mm", "tip_z_mm"]
Q = ["q_pitch_mm", "q_yaw_mm"]
MAX_DELAY = 5  # largest delay the step holds can show, steps
MIN_STEP_EVENTS = 3
MIN_DELAY_CONTRAST = 4.0  # energy at the chosen lag over the next best lag
MIN_NOISE_DOF = 100
MAX_BACKLASH_SD_MM = 0.01
POLY_DEGREE = 5  # tip along a sweep as a polynomial of the actuated pull


class FitError(ValueError):
    """The log cannot identify a parameter: ``str(exc)`` says which and why (one line);
    ``advice`` names the likely cause and what to change (the second line of the
    pipeline's error)."""

    def __init__(self, message: str, advice: str):
        super().__init__(message)
        self.advice = advice


# a log that stops early misses the later segments: what most counts below come short by
CUT_SHORT = ("a run stopped before its end records too few: rerun stage=calibrate to the "
             "end (a link that dropped says so above)")


@dataclass(frozen=True)
class Estimate:
    """A value with its 1-sigma uncertainty and how it was found."""

    value: float
    sd: float
    note: str = ""


def segments(log: pd.DataFrame) -> list[pd.DataFrame]:
    """The log split by segment, each in step order with a fresh index."""
    return [g.sort_values("step").reset_index(drop=True) for _, g in log.groupby("segment")]


def held_samples(seg: pd.DataFrame) -> np.ndarray:
    """(n,) True where the tracker repeated its previous sample exactly (a dropout).

    A noisy tracker never repeats a float triple by chance; a noiseless one repeats every
    sample at rest, so if most rest samples repeat, none is taken as a dropout.
    """
    tip = seg[TIP].to_numpy()
    same = np.zeros(len(seg), dtype=bool)
    same[1:] = np.all(tip[1:] == tip[:-1], axis=1)
    rest = seg["hold"].to_numpy() >= 0
    if rest.any() and same[rest].mean() > 0.5:
        return np.zeros(len(seg), dtype=bool)
    return same


def dropout(segs: list[pd.DataFrame]) -> Estimate:
    """Fraction of held samples (binomial uncertainty)."""
    held = np.concatenate([held_samples(s) for s in segs])
    n = max(len(held), 1)
    p = float(held.mean()) if len(held) else 0.0
    return Estimate(p, float(np.sqrt(max(p * (1 - p), 1.0 / n) / n)), f"{int(held.sum())}/{n}")


def delay(segs: list[pd.DataFrame], max_delay: int = MAX_DELAY) -> tuple[Estimate, np.ndarray]:
    """Delay (steps) from the sharp steps: the lag of the tip's jump after each command step.

    Returns the estimate (sd 0: an exact integer) and the jump energy per lag (mm^2),
    summed over the step events (a cross-correlation of the tip increments with the
    command's unit impulses).
    """
    energy = np.zeros(max_delay + 1)
    n_events = 0
    for seg in segs:
        tip = seg[TIP].to_numpy()
        for k0 in np.flatnonzero(seg["phase"].to_numpy() == "step"):
            if k0 + max_delay >= len(seg) or k0 < 1:
                continue
            n_events += 1
            for lag in range(max_delay + 1):
                energy[lag] += float(np.sum((tip[k0 + lag] - tip[k0 + lag - 1]) ** 2))
    if n_events < MIN_STEP_EVENTS:
        raise FitError(f"delay_steps: the log has {n_events} sharp steps (phase 'step'); "
                       f"at least {MIN_STEP_EVENTS} are needed", CUT_SHORT)
    best = int(np.argmax(energy))
    rest = np.delete(energy, best)
    contrast = energy[best] / max(float(rest.max()), 1e-300)
    if contrast < MIN_DELAY_CONTRAST:
        raise FitError(f"delay_steps: no clear lag in the step responses (jump energy "
                       f"{np.round(energy, 4).tolist()} mm^2 at lags 0..{max_delay}; the best "
                       f"is {contrast:.1f}x the next, {MIN_DELAY_CONTRAST:g}x needed)",
                       "the tip does not jump when the motors do: check that the motors follow "
                       "the commands and that the tracker sees the tip at every sample")
    return Estimate(float(best), 0.0, f"{n_events} steps, contrast {contrast:.0f}x"), energy


def hold_mask(seg: pd.DataFrame, settle: int) -> np.ndarray:
    """(n,) rows of holds past their first ``settle`` samples, dropouts excluded."""
    hid = seg["hold"].to_numpy()
    first = np.zeros(len(seg), dtype=int)
    for h in np.unique(hid[hid >= 0]):
        idx = np.flatnonzero(hid == h)
        first[idx] = np.arange(len(idx))
    return (hid >= 0) & (first >= settle) & ~held_samples(seg)


def noise(segs: list[pd.DataFrame], settle: int) -> Estimate:
    """Tracker noise (mm per axis): pooled std of repeated holds about each hold's mean."""
    ss, dof = 0.0, 0
    for seg in segs:
        ok = hold_mask(seg, settle)
        tip, hid = seg[TIP].to_numpy(), seg["hold"].to_numpy()
        for h in np.unique(hid[ok]):
            x = tip[ok & (hid == h)]
            if len(x) >= 2:
                ss += float(np.sum((x - x.mean(axis=0)) ** 2))
                dof += 3 * (len(x) - 1)
    if dof < MIN_NOISE_DOF:
        raise FitError(f"noise_mm: {dof} degrees of freedom in repeated holds (after "
                       f"{settle} settling samples per hold); at least {MIN_NOISE_DOF} needed",
                       f"the holds are too short for a {settle}-sample settling (a long delay "
                       f"or a robot that keeps creeping), or {CUT_SHORT}")
    sigma = float(np.sqrt(ss / dof))
    return Estimate(sigma, sigma / np.sqrt(2 * dof), f"{dof} dof")


def actuated(q_mm: np.ndarray, delay_steps: int, width_mm: float) -> np.ndarray:
    """Pulls (n, 2) mm the motors execute: the command ``delay_steps`` late (zero before),
    through a play operator of ``width_mm`` per axis started at 0 (the state of a reset)."""
    q = np.asarray(q_mm, dtype=float)
    d = int(delay_steps)
    late = np.vstack([np.zeros((d, 2)), q[: len(q) - d]]) if d else q
    return _play(np.ascontiguousarray(late), 0.5 * float(width_mm))


@njit(cache=True)
def _play(x, half):
    out = np.empty_like(x)
    y0, y1 = 0.0, 0.0
    for k in range(x.shape[0]):
        y0 = min(max(y0, x[k, 0] - half), x[k, 0] + half)
        y1 = min(max(y1, x[k, 1] - half), x[k, 1] + half)
        out[k, 0], out[k, 1] = y0, y1
    return out


def _sweeps(seg: pd.DataFrame) -> list[np.ndarray]:
    """Row indices of the sweep samples, per swept axis (axes with no sweep omitted)."""
    q = seg[Q].to_numpy()
    dq = np.abs(np.diff(q, axis=0, prepend=q[:1]))
    sweep = (seg["phase"].to_numpy() == "sweep") & ~held_samples(seg)
    axis = np.argmax(dq, axis=1)
    return [idx for a in range(2) if len(idx := np.flatnonzero(sweep & (axis == a)))]


def _sweep_ss(segs, d: int, width: float) -> tuple[float, int]:
    """Residual sum of squares (mm^2) of the sweeps about per-sweep polynomials of the
    actuated pull, and the number of residuals."""
    ss, n = 0.0, 0
    for seg in segs:
        qa = actuated(seg[Q].to_numpy(), d, width)
        tip = seg[TIP].to_numpy()
        for idx in _sweeps(seg):
            x = qa[idx, int(np.argmax(np.ptp(qa[idx], axis=0)))]
            basis = np.vander((x - x.mean()) / max(np.ptp(x), 1e-9), POLY_DEGREE + 1)
            coef, *_ = np.linalg.lstsq(basis, tip[idx], rcond=None)
            ss += float(np.sum((tip[idx] - basis @ coef) ** 2))
            n += tip[idx].size
    return ss, n


def backlash(segs: list[pd.DataFrame], delay_steps: int) -> Estimate:
    """Backlash width (mm): the play that best lines up the sweeps' up and down branches.

    The tip along a sweep is a smooth function of the actuated pull; a play of width ``b``
    makes the commanded branches of opposite direction ``b`` apart, so the width that
    collapses them onto one polynomial is the backlash. Uncertainty from the curvature of
    the residual sum of squares.
    """
    segs = [s for s in segs if _sweeps(s)]
    reversals = 0
    for seg in segs:
        for idx in _sweeps(seg):
            q = seg[Q].to_numpy()[idx]
            s = np.sign(np.diff(q[:, int(np.argmax(np.ptp(q, axis=0)))]))
            s = s[s != 0]
            reversals += int(np.sum(s[1:] != s[:-1]))
    if reversals < 2:
        raise FitError(f"backlash_mm: the log has {reversals} direction reversals in sweeps "
                       "(phase 'sweep'); at least 2 are needed", CUT_SHORT)
    grid = np.linspace(0.0, 0.5, 26)
    ss = np.array([_sweep_ss(segs, delay_steps, w)[0] for w in grid])
    from scipy.optimize import minimize_scalar

    b0 = grid[int(np.argmin(ss))]
    res = minimize_scalar(lambda w: _sweep_ss(segs, delay_steps, w)[0],
                          bounds=(max(b0 - 0.02, 0.0), b0 + 0.02), method="bounded",
                          options={"xatol": 1e-5})
    width = float(res.x)
    ss_min, n = _sweep_ss(segs, delay_steps, width)
    eps = 0.004
    lo = max(width - eps, 0.0)
    hi = lo + 2 * eps
    mid = 0.5 * (lo + hi)
    curv = (_sweep_ss(segs, delay_steps, hi)[0] - 2 * _sweep_ss(segs, delay_steps, mid)[0]
            + _sweep_ss(segs, delay_steps, lo)[0]) / eps**2
    sigma2 = ss_min / max(n - 3 * (POLY_DEGREE + 2), 1)
    sd = float(np.sqrt(2 * sigma2 / curv)) if curv > 0 else np.inf
    if not sd <= MAX_BACKLASH_SD_MM:
        raise FitError(f"backlash_mm: the sweeps pin it to +-{sd:.3g} mm only "
                       f"({MAX_BACKLASH_SD_MM} mm needed)", "the tip along a sweep is noisier "
                       "than a smooth response (tracker noise, or a robot that slips): check "
                       "the tracker, then sweep slower or longer")
    return Estimate(width, sd, f"{reversals} reversals, {n} residuals")
