"""Joint least squares of the statics: rod diameter, cable stiffness, pretension, capstan
friction and the tracker's registration offset, from the hold means at every payload.

With delay and backlash known (:mod:`madqn.calibration.separable`), each hold's actuated
pull is known, so one hold is one static solve of the twin (``make_plant("twin", ...)``
with the effects off but capstan friction, at the hold's payload). The residuals are the
hold means minus the model tip minus one offset (3,) mm, weighted by ``sqrt(n) / sigma``;
the covariance is ``(J^T J)^-1`` scaled by the reduced chi-square when it exceeds 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from madqn.calibration.separable import CUT_SHORT, TIP, FitError, Q, actuated, hold_mask
from madqn.plant import make_plant

FITTED = ("rod_d_mm", "k_cable_N_per_mm", "pretension_N", "capstan_mu")
# internal coordinates: rod diameter and friction as they are, stiffness and pretension in logs
_LOG = (False, True, True, False)
STARTS = tuple((1.0, k, t, 0.15) for k, t in ((20.0, 0.5), (20.0, 1.0), (10.0, 2.0)))
STARTS_NFEV = 5
FD_STEP = 1e-4  # forward difference in the internal coordinates
BOUNDS = ((0.3, 3.0), (1.0, 300.0), (0.05, 10.0), (0.0, 0.6))
MAX_JUMP_MM = 1.0  # a model solve moves at most this far in cable space (warm start)
MIN_HOLDS_PER_PAYLOAD = 5


@dataclass
class Holds:
    """Hold means: payload (m,) g, actuated pulls (m, 2) mm, mean tip (m, 3) mm, samples (m,)."""

    payload_g: np.ndarray
    q_act_mm: np.ndarray
    tip_mm: np.ndarray
    n: np.ndarray


@dataclass
class StaticsFit:
    """Fitted values and 1-sigma uncertainties (twin keyword names), the offset (3,) mm and
    its sd, the correlation matrix of :data:`FITTED`, the reduced chi-square, the holds."""

    values: dict[str, float]
    sd: dict[str, float]
    offset_mm: np.ndarray
    offset_sd_mm: np.ndarray
    correlation: np.ndarray
    chi2_red: float
    holds: Holds


def hold_means(segs: list[pd.DataFrame], delay_steps: int, backlash_mm: float,
               settle: int) -> Holds:
    """Mean tip of every hold past ``settle`` samples, with the pull the motors executed."""
    rows = []
    for seg in segs:
        ok = hold_mask(seg, settle)
        qa = actuated(seg[Q].to_numpy(), delay_steps, backlash_mm)
        tip, hid = seg[TIP].to_numpy(), seg["hold"].to_numpy()
        for h in np.unique(hid[ok]):
            sel = ok & (hid == h)
            rows.append((float(seg["payload_g"].iloc[0]), qa[sel][-1], tip[sel].mean(axis=0),
                         int(sel.sum())))
    if not rows:
        return Holds(np.zeros(0), np.zeros((0, 2)), np.zeros((0, 3)), np.zeros(0, dtype=int))
    p, q, t, n = zip(*rows, strict=True)
    return Holds(np.array(p), np.array(q), np.array(t), np.array(n))


def static_tips(values: dict, payload_g: float, q_act_mm: np.ndarray,
                base: dict | None = None) -> np.ndarray:
    """Noise-free twin tips (m, 3) mm at the actuated pulls (m, 2) mm, visited in order.

    ``values``: twin keywords (any of :data:`FITTED`); ``base``: the robot's other twin
    keywords (geometry). Each pull is reached in jumps of at most ``MAX_JUMP_MM`` and
    solved once more in place, so the capstan factor (from the previous shape) settles.
    """
    plant = make_plant("twin", effects=False, payload_g=float(payload_g),
                       **{**(base or {}), **values})
    plant.reset(seed=0)
    out = np.empty((len(q_act_mm), 3))
    for i, q in enumerate(q_act_mm):
        n = max(int(np.ceil(np.max(np.abs(q - plant.q_mm)) / MAX_JUMP_MM)), 1)
        start = plant.q_mm.copy()
        for k in range(1, n + 2):
            plant.step(start + (q - start) * min(k, n) / n - plant.q_mm)
        out[i] = plant.last.true_tip_mm
    return out


def payload_sag_mm(holds: Holds, same_q_mm: float = 0.05) -> float:
    """Median tip displacement (mm) between the heaviest and the lightest payload at the
    same pulls (holds within ``same_q_mm``): what the rod's stiffness is read from. NaN if
    no hold pairs up."""
    light, heavy = (holds.payload_g == g for g in (holds.payload_g.min(), holds.payload_g.max()))
    if not light.any() or not heavy.any():
        return float("nan")
    ql, tl = holds.q_act_mm[light], holds.tip_mm[light]
    sags = []
    for q, tip in zip(holds.q_act_mm[heavy], holds.tip_mm[heavy], strict=True):
        d = np.linalg.norm(ql - q, axis=1)
        if d.min() <= same_q_mm:
            sags.append(float(np.linalg.norm(tip - tl[np.argmin(d)])))
    return float(np.median(sags)) if sags else float("nan")


def _values(x: np.ndarray) -> dict[str, float]:
    return {k: float(np.exp(v) if lg else v) for k, v, lg in zip(FITTED, x, _LOG, strict=True)}


def fit_statics(holds: Holds, sigma_mm: float, base: dict | None = None) -> StaticsFit:
    """Least squares of :data:`FITTED` and the offset on the hold means (see module doc)."""
    levels = np.unique(holds.payload_g)
    counts = [int(np.sum(holds.payload_g == g)) for g in levels]
    if len(levels) < 2 or np.ptp(levels) < 10.0 or min(counts) < MIN_HOLDS_PER_PAYLOAD:
        raise FitError(f"rod_d_mm: holds at payloads {levels.tolist()} g ({counts} holds); "
                       f"the stiffness needs >= {MIN_HOLDS_PER_PAYLOAD} holds at each of two "
                       "or more payloads at least 10 g apart",
                       "set payload.payloads_g to two or more payloads at least 10 g apart; "
                       f"with those set, {CUT_SHORT}")
    # pretension and cable stiffness leave local minima (which cable goes slack where):
    # short starts on every other hold, then the best one to convergence on all of them
    coarse = _Problem(_subset(holds, slice(None, None, 2)), sigma_mm, base)
    trial = min((coarse.solve(coarse.start(s), STARTS_NFEV) for s in STARTS),
                key=lambda r: r.cost)
    problem = _Problem(holds, sigma_mm, base)
    res = problem.solve(trial.x, 60)
    J = problem.jac(res.x)
    dof = max(res.fun.size - res.x.size, 1)
    chi2 = float(res.fun @ res.fun / dof)
    cov = np.linalg.pinv(J.T @ J) * max(chi2, 1.0)
    sd_z = np.sqrt(np.diag(cov))
    vals = _values(res.x[:4])
    sd = {k: float(sd_z[i] * (vals[k] if _LOG[i] else 1.0)) for i, k in enumerate(FITTED)}
    corr = cov[:4, :4] / np.outer(sd_z[:4], sd_z[:4])
    return StaticsFit(vals, sd, res.x[4:].copy(), sd_z[4:].copy(), corr, chi2, holds)


def _subset(holds: Holds, sel) -> Holds:
    return Holds(holds.payload_g[sel], holds.q_act_mm[sel], holds.tip_mm[sel], holds.n[sel])


class _Problem:
    """Residuals ``z -> (mean - model - offset) sqrt(n) / sigma`` and their Jacobian, with
    ``z`` = internal :data:`FITTED` coordinates (4) then the offset (3) mm."""

    def __init__(self, holds: Holds, sigma_mm: float, base: dict | None):
        self.holds, self.base = holds, base
        self.w = np.sqrt(holds.n)[:, None] / max(sigma_mm, 1e-3)
        self.levels = np.unique(holds.payload_g)
        self.groups = [np.flatnonzero(holds.payload_g == g) for g in self.levels]
        self._key, self._tips = b"", None
        self.lo = [np.log(b[0]) if lg else b[0] for b, lg in zip(BOUNDS, _LOG, strict=True)]
        self.hi = [np.log(b[1]) if lg else b[1] for b, lg in zip(BOUNDS, _LOG, strict=True)]

    def model(self, x: np.ndarray) -> np.ndarray:
        tips = np.empty_like(self.holds.tip_mm)
        for g, idx in zip(self.levels, self.groups, strict=True):
            tips[idx] = static_tips(_values(x), g, self.holds.q_act_mm[idx], self.base)
        return tips

    def tips_at(self, x: np.ndarray) -> np.ndarray:
        if np.asarray(x).tobytes() != self._key:
            self._key, self._tips = np.asarray(x).tobytes(), self.model(x)
        return self._tips

    def start(self, values: tuple) -> np.ndarray:
        x0 = np.array([np.log(v) if lg else v for v, lg in zip(values, _LOG, strict=True)])
        return np.concatenate([x0, np.mean(self.holds.tip_mm - self.tips_at(x0), axis=0)])

    def fun(self, z: np.ndarray) -> np.ndarray:
        return ((self.holds.tip_mm - self.tips_at(z[:4]) - z[4:]) * self.w).ravel()

    def jac(self, z: np.ndarray) -> np.ndarray:
        m0, cols = self.tips_at(z[:4]), []
        for i in range(4):
            dz = np.zeros(4)
            dz[i] = FD_STEP
            cols.append((-(self.model(z[:4] + dz) - m0) * self.w).ravel() / FD_STEP)
        for a in range(3):
            e = np.zeros_like(self.holds.tip_mm)
            e[:, a] = -1.0
            cols.append((e * self.w).ravel())
        return np.array(cols).T

    def solve(self, z0: np.ndarray, max_nfev: int):
        from scipy.optimize import least_squares

        return least_squares(self.fun, z0, jac=self.jac, bounds=(self.lo + [-5.0] * 3,
                             self.hi + [5.0] * 3), x_scale="jac", xtol=1e-10, ftol=1e-10,
                             max_nfev=max_nfev)
