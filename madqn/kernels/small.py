"""Small fixed-order linear algebra in plain IEEE arithmetic (no BLAS/LAPACK).

LAPACK's ``gesv`` (``np.linalg.solve``) runs the bundled OpenBLAS, which picks its kernels
by CPU; a 2x2 system needs none of that. Every operation here is one elementwise numpy
add, multiply or divide, each correctly rounded in every SIMD lane, in the order written.
"""

from __future__ import annotations

import numpy as np


def solve2(a00, a01, a10, a11, b0, b1) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``[[a00, a01], [a10, a11]] x = (b0, b1)`` by Cramer's rule, elementwise.

    Arguments broadcast (any shape, float64); returns ``(x0, x1)``. Meant for the
    well-conditioned systems of the run (a damped Gauss-Newton Hessian, a Newton step on
    two angles); a singular system gives inf or nan, as ``1 / 0`` does.
    """
    det = a00 * a11 - a01 * a10
    x0 = (b0 * a11 - a01 * b1) / det
    x1 = (a00 * b1 - a10 * b0) / det
    return x0, x1
