"""First-order and total Sobol indices of a function over the unit cube (readings item 22).

Saltelli et al. 2010 ("Variance based sensitivity analysis of model output", Comput. Phys.
Commun. 181): A and B the two halves of one scrambled Sobol set of 2d columns (N rows
each), ``A_B^i`` A with its column i from B. First order ``S_i = mean(f(B) (f(A_B^i) -
f(A))) / V``, total (Jansen 1999) ``T_i = mean((f(A) - f(A_B^i))^2) / (2 V)``, V the
variance of f over A and B together. N (d + 2) evaluations.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.stats import qmc


def indices(f: Callable[[np.ndarray], np.ndarray], d: int, m: int = 12, seed: int = 0
            ) -> tuple[np.ndarray, np.ndarray]:
    """First-order and total indices (d,), (d,) of ``f`` (q, d) -> (q,) over [0, 1]^d with
    N = 2^m base rows."""
    base = qmc.Sobol(2 * d, scramble=True, seed=seed).random_base2(m)
    a, b = base[:, :d], base[:, d:]
    n = len(a)
    mixed = np.repeat(a[None], d, axis=0)  # (d, N, d): A_B^i for each i
    for i in range(d):
        mixed[i, :, i] = b[:, i]
    y = np.asarray(f(np.concatenate([a, b, mixed.reshape(d * n, d)])), dtype=float)
    fa, fb, fab = y[:n], y[n:2 * n], y[2 * n:].reshape(d, n)
    var = np.var(np.concatenate([fa, fb]))
    if var == 0:
        return np.zeros(d), np.zeros(d)
    first = np.mean(fb * (fab - fa), axis=1) / var
    total = 0.5 * np.mean((fa - fab) ** 2, axis=1) / var
    return first, total
