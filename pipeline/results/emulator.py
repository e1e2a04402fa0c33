"""Gaussian-process emulators of the simulator's observations (docs/readings.md item 22).

One :class:`Emulator` per observation: scikit-learn's ``GaussianProcessRegressor`` on the
inputs' unit coordinates, output the log of a point's seed-mean RMS, kernel a constant
times an anisotropic Matern (nu = 2.5) plus white noise, each point's own seed noise on the
log mean passed as its fixed ``alpha``. Predictions come back on the log scale and in mm
(the log-normal's mean and variance); :meth:`Emulator.loo` gives the closed-form
leave-one-out standardised errors at the fitted hyperparameters.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import minimize
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

LENGTH_BOUNDS = (0.05, 100.0)  # unit ranges: from a twentieth of the range to inert
NOISE_BOUNDS = (1e-8, 1.0)  # the white term's variance of the normalised log output
LOO_ACCEPT = 0.90  # the fraction of LOO errors inside +-2 that accepts an emulator
BATCH = 8192  # rows per prediction batch (bounds the cross-kernel's memory)
# fitted hyperparameters by the digest of what they were fitted to: each wave's design
# refits every wave before it, so each fit runs once per machine; with the stored theta
# scikit-learn computes the same posterior bit for bit (tests/test_emulator.py)
MEMO_DIR = Path(__file__).resolve().parents[2] / ".cache" / "emulators"
MEMO_VERSION = 1  # bump when fit's kernel, bounds or optimiser change


def log_mean_and_noise(rms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The log of each point's seed mean and that log's noise variance ``s^2 / (n m^2)``
    (the delta method). rms (p, n) in mm over n seeds; returns (p,), (p,)."""
    rms = np.asarray(rms, dtype=float)
    n = rms.shape[1]
    m = rms.mean(axis=1)
    s2 = rms.var(axis=1, ddof=1)
    return np.log(m), s2 / (n * m ** 2)


@dataclass
class Emulator:
    """A fitted emulator of one observation: the regressor, the training inputs (p, d) in
    unit coordinates and the training log means (p,) with their noise variances (p,)."""

    gp: GaussianProcessRegressor
    x: np.ndarray
    y: np.ndarray
    noise: np.ndarray

    @property
    def length_scales(self) -> np.ndarray:
        """The fitted Matern length scales (d,), in unit ranges."""
        return np.atleast_1d(self.gp.kernel_.k1.k2.length_scale).astype(float)

    @property
    def white(self) -> float:
        """The fitted white-noise variance on the normalised log scale."""
        return float(self.gp.kernel_.k2.noise_level)

    def predict_log(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and variance (q,), (q,) of ``log m`` at unit points ``x`` (q, d); the
        variance includes the white term (lack of fit is the emulator's error)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        mu, var = np.empty(len(x)), np.empty(len(x))
        for a in range(0, len(x), BATCH):
            m, s = self.gp.predict(x[a:a + BATCH], return_std=True)
            mu[a:a + BATCH], var[a:a + BATCH] = m, s ** 2
        return mu, var

    def predict_mm(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The log-normal's mean and variance of the RMS (q,) in mm and mm^2."""
        mu, v = self.predict_log(x)
        return np.exp(mu + v / 2), np.expm1(v) * np.exp(2 * mu + v)

    def mean_log(self, x: np.ndarray) -> np.ndarray:
        """``mu`` (q,): the emulator's mean of ``log m`` alone (no variance)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        out = np.empty(len(x))
        for a in range(0, len(x), BATCH):
            out[a:a + BATCH] = self.gp.predict(x[a:a + BATCH])
        return out

    def mean_mm(self, x: np.ndarray) -> np.ndarray:
        """``exp(mu)`` (q,) in mm: the emulator's mean alone (for the Sobol indices)."""
        return np.exp(self.mean_log(x))

    def loo(self) -> np.ndarray:
        """Leave-one-out standardised errors (p,) of the training log means at the fitted
        hyperparameters (Rasmussen and Williams 2006, eq. 5.12), each point's noise in
        its predictive variance. Scale-free, so the normalised outputs serve."""
        k_inv = cho_solve((self.gp.L_, True), np.eye(len(self.x)))
        diag = np.diag(k_inv)
        resid = self.gp.alpha_ / diag  # y_i - mu_-i on the normalised scale
        return resid * np.sqrt(diag)  # divided by sd_-i = 1 / sqrt(diag)


def _lml(theta: np.ndarray, d2: np.ndarray, y: np.ndarray, alpha: np.ndarray
         ) -> tuple[float, np.ndarray]:
    """The log marginal likelihood of the kernel ``c Matern_5/2(l) + w`` (theta = log of
    ``[c, l_1..l_d, w]``, scikit-learn's order) and its gradient, for squared differences
    ``d2`` (d, p, p), normalised outputs y (p,) and fixed noise alpha (p,). The same
    number as ``GaussianProcessRegressor.log_marginal_likelihood`` (a test checks it), in
    one tensor contraction per gradient instead of a (p, p, d) kernel gradient."""
    c, ls, w = np.exp(theta[0]), np.exp(theta[1:-1]), np.exp(theta[-1])
    scaled = d2 / (ls ** 2)[:, None, None]
    r = np.sqrt(scaled.sum(axis=0))
    e = np.exp(-np.sqrt(5.0) * r)
    k_m = (1.0 + np.sqrt(5.0) * r + 5.0 / 3.0 * r ** 2) * e
    k = c * k_m
    k[np.diag_indices_from(k)] += w + alpha
    try:
        factor = cho_factor(k, lower=True)
    except np.linalg.LinAlgError:
        return -np.inf, np.zeros_like(theta)
    a = cho_solve(factor, y)
    lml = (-0.5 * y @ a - np.log(np.diag(factor[0])).sum()
           - 0.5 * len(y) * np.log(2 * np.pi))
    inner = np.outer(a, a) - cho_solve(factor, np.eye(len(y)))  # a a' - K^-1
    grad = np.empty_like(theta)
    grad[0] = 0.5 * np.sum(inner * k_m) * c
    # d K / d log l_k = c (5/3) (1 + sqrt5 r) exp(-sqrt5 r) d2_k / l_k^2
    g = inner * (c * 5.0 / 3.0 * (1.0 + np.sqrt(5.0) * r) * e)
    grad[1:-1] = 0.5 * np.tensordot(scaled, g, axes=([1, 2], [0, 1]))
    grad[-1] = 0.5 * np.trace(inner) * w
    return float(lml), grad


def _memo_path(memo_dir: Path, x: np.ndarray, rms: np.ndarray) -> Path:
    h = hashlib.sha256(f"{MEMO_VERSION} {LENGTH_BOUNDS} {NOISE_BOUNDS}".encode())
    for a in (x, np.asarray(rms, dtype=float)):
        h.update(str(a.shape).encode() + np.ascontiguousarray(a).tobytes())
    return Path(memo_dir) / f"{h.hexdigest()[:32]}.json"


def fit(x: np.ndarray, rms: np.ndarray, memo_dir: Path | None = MEMO_DIR) -> Emulator:
    """Fit an emulator to unit points ``x`` (p, d) and their per-seed RMS ``rms`` (p, n)
    in mm (item 22: log seed mean, fixed per-point noise, Matern 5/2 + white). The fitted
    hyperparameters are kept under ``memo_dir`` (None: neither read nor kept)."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    y, noise = log_mean_and_noise(rms)
    d = x.shape[1]
    scale = float(np.var(y)) if len(y) > 1 and np.var(y) > 0 else 1.0
    kernel = (ConstantKernel(1.0, (1e-3, 1e3))
              * Matern(np.ones(d), LENGTH_BOUNDS, nu=2.5)
              + WhiteKernel(1e-3, NOISE_BOUNDS))
    alpha = noise / scale + 1e-10  # on the normalised scale the regressor fits on
    y_norm = (y - y.mean()) / np.sqrt(scale)
    d2 = (x.T[:, :, None] - x.T[:, None, :]) ** 2

    memo = _memo_path(memo_dir, x, rms) if memo_dir is not None else None

    def optimizer(_obj, theta0: np.ndarray, bounds: np.ndarray) -> tuple[np.ndarray, float]:
        if memo is not None and memo.exists():
            found = json.loads(memo.read_text())
            return np.array(found["theta"], dtype=float), float(found["fun"])
        # scikit-learn's own objective builds a (p, p, d) gradient per call; this one is
        # the same function (tests/test_emulator.py), L-BFGS-B as scikit-learn's default
        res = minimize(lambda t: tuple(-v for v in _lml(t, d2, y_norm, alpha)), theta0,
                       jac=True, method="L-BFGS-B", bounds=bounds)
        if memo is not None:
            memo.parent.mkdir(parents=True, exist_ok=True)
            tmp = memo.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(json.dumps({"theta": [float(t) for t in res.x],
                                       "fun": float(res.fun)}))
            tmp.replace(memo)  # atomic: parallel designs never read half a file
        return res.x, float(res.fun)

    gp = GaussianProcessRegressor(kernel, alpha=alpha, normalize_y=True,
                                  optimizer=optimizer, n_restarts_optimizer=0)
    with warnings.catch_warnings():
        # a length scale at its upper bound is a finding (the input is inert), not a fault
        warnings.simplefilter("ignore", ConvergenceWarning)
        gp.fit(x, y)
    return Emulator(gp, x, y, noise)


def loo_fraction(errors: np.ndarray, within: float = 2.0) -> float:
    """The fraction of standardised errors inside ``+-within``."""
    errors = np.asarray(errors, dtype=float)
    return float(np.mean(np.abs(errors) <= within))
