"""Elementwise transcendental functions, on every host the same.

numpy dispatches ``np.sin``, ``np.cos``, ``np.arctan2``, ``np.power``... by CPU (SVML on
AVX-512 hosts, Highway or its own SIMD code elsewhere), and glibc's libm picks its own
variants by CPU too (``__sin_fma``, ``__exp_fma``... on CPUs with FMA), so one array gives
different last bits on different CPUs. ``sin``, ``cos``, ``exp`` and ``arctan2`` here are
:mod:`madqn.kernels.fdlibm`'s (IEEE basic operations only); ``hypot`` calls the C
library's (glibc's has one variant on x86-64, no FMA one). Each runs
once per element in a numba loop compiled without fastmath and without a vector math
library, so the result does not depend on the vector width either. Shapes and dtypes: any
array-like of float64 in, the same shape of float64 out; a scalar in gives a numpy float64
(a float subclass), through the same kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from madqn.kernels import fdlibm


@njit(cache=True)
def _cos(x):
    out = np.empty(x.shape)
    for i, v in np.ndenumerate(x):
        out[i] = fdlibm.cos(v)
    return out


@njit(cache=True)
def _sin(x):
    out = np.empty(x.shape)
    for i, v in np.ndenumerate(x):
        out[i] = fdlibm.sin(v)
    return out


@njit(cache=True)
def _exp(x):
    out = np.empty(x.shape)
    for i, v in np.ndenumerate(x):
        out[i] = fdlibm.exp(v)
    return out


@njit(cache=True)
def _arctan2(a, b):
    out = np.empty(a.shape)
    for i, v in np.ndenumerate(a):
        out[i] = fdlibm.atan2(v, b[i])
    return out


@njit(cache=True)
def _hypot(a, b):
    out = np.empty(a.shape)
    for i, v in np.ndenumerate(a):
        out[i] = math.hypot(v, b[i])
    return out


def _unary(kernel, x):
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0:  # through the same kernel (CPython's hypot is not libm's)
        return kernel(a.reshape(1))[0]
    return kernel(a)


def _binary(kernel, x, y):
    a, b = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if a.shape != b.shape:
        shape = np.broadcast_shapes(a.shape, b.shape)
        a, b = np.broadcast_to(a, shape), np.broadcast_to(b, shape)
    if a.ndim == 0:
        return kernel(a.reshape(1), b.reshape(1))[0]
    return kernel(a, b)


def cos(x):
    """``cos(x)`` elementwise, x in rad."""
    return _unary(_cos, x)


def sin(x):
    """``sin(x)`` elementwise, x in rad."""
    return _unary(_sin, x)


def exp(x):
    """``exp(x)`` elementwise."""
    return _unary(_exp, x)


def arctan2(y, x):
    """``atan2(y, x)`` elementwise in rad (numpy's argument order), broadcast."""
    return _binary(_arctan2, y, x)


def hypot(x, y):
    """``sqrt(x^2 + y^2)`` elementwise without overflow, broadcast."""
    return _binary(_hypot, x, y)


def norm3(v) -> float:
    """Euclidean length of a 3-vector in a fixed order (no BLAS ``dot``)."""
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (3,):
        raise ValueError(f"norm3 needs a 3-vector\n  got shape {a.shape}")
    return math.sqrt(float(a[0]) * float(a[0]) + float(a[1]) * float(a[1])
                     + float(a[2]) * float(a[2]))
