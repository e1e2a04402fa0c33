"""Elementwise transcendental functions through the C library, on every host the same.

numpy dispatches ``np.sin``, ``np.cos``, ``np.arctan2``, ``np.power``... by CPU (SVML on
AVX-512 hosts, Highway or its own SIMD code elsewhere), so one array gives different last
bits on different CPUs. These wrappers call the C library's scalar function (glibc's
libm; Python's ``math`` calls the same functions but for ``hypot``, which CPython
computes its own way) once per element from a numba
loop compiled without fastmath and without a vector math library, so the result does not
depend on the vector width. Shapes and dtypes: any array-like of float64 in, the same
shape of float64 out; a scalar in gives a numpy float64 (a float subclass), through
the same kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _cos(x):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = math.cos(x[i])
    return out


@njit(cache=True)
def _sin(x):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = math.sin(x[i])
    return out


@njit(cache=True)
def _exp(x):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = math.exp(x[i])
    return out


@njit(cache=True)
def _arctan2(y, x):
    out = np.empty_like(y)
    for i in range(y.size):
        out[i] = math.atan2(y[i], x[i])
    return out


@njit(cache=True)
def _hypot(x, y):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = math.hypot(x[i], y[i])
    return out


def _unary(kernel, x):
    a = np.asarray(x, dtype=np.float64)
    out = kernel(np.ascontiguousarray(a).ravel()).reshape(a.shape)
    return out[()] if a.ndim == 0 else out


def _binary(kernel, x, y):
    a, b = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
    out = kernel(np.ascontiguousarray(a).ravel(), np.ascontiguousarray(b).ravel())
    return out.reshape(a.shape)[()] if a.ndim == 0 else out.reshape(a.shape)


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
