"""Scalar ``sin``, ``cos``, ``exp`` and ``atan2`` in IEEE basic operations only: the same
bits on every host.

glibc picks its libm's variants by CPU (ifunc): on a CPU with FMA ``exp``, ``sin``, ``cos``,
``atan2``, ``pow``... are ``__exp_fma``, ``__sin_fma``..., whose last bits differ from the
plain variants' in about one call in a thousand, so a run calling the C library's functions
writes different bytes on a CPU without FMA. These are Sun's fdlibm algorithms as FreeBSD's
msun keeps them (``e_rem_pio2.c``, ``k_sin.c``, ``k_cos.c``, ``e_exp.c``, below 1 ulp;
``s_atan.c``, ``e_atan2.c``, below 2 ulp),
compiled by numba without fastmath, so no multiply-add is fused and every operation is a
correctly rounded IEEE ``+ - * /``: the result depends on nothing but the input. Scalars in
and out (float64); callable from other numba kernels.

The argument reduction of ``sin`` and ``cos`` is Cody-Waite's in up to three parts of pi/2,
exact for ``|x| < 2^20 pi/2`` (about 1.6e6 rad); beyond it they return NaN (no
angle on the run's path comes near).
"""

from __future__ import annotations

import math

from numba import njit

_INVPIO2 = 6.36619772367581382433e-01
_PIO2_1, _PIO2_1T = 1.57079632673412561417e+00, 6.07710050650619224932e-11
_PIO2_2, _PIO2_2T = 6.07710050630396597660e-11, 2.02226624879595063154e-21
_PIO2_3, _PIO2_3T = 2.02226624871116645580e-21, 8.47842766036889956997e-32
_PIO4 = 7.85398163397448278999e-01
_REDUCE_BELOW = 1647099.3291652855  # 2^20 pi/2: n * _PIO2_1 exact below it

_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11

_LN2_HI, _LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10
_INVLN2 = 1.44269504088896338700e+00
_P1, _P2, _P3 = 1.66666666666666019037e-01, -2.77777777770155933842e-03, 6.61375632143793436117e-05
_P4, _P5 = -1.65339022054652515390e-06, 4.13813679705723846039e-08
_EXP_OVER, _EXP_UNDER = 7.09782712893383973096e+02, -7.45133219101941108420e+02


@njit(cache=True)
def _ksin(x, y):
    """sin(x + y) for |x + y| <= ~pi/4, y the tail of the reduced argument (k_sin.c)."""
    z = x * x
    v = z * x
    r = _S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))
    return x - ((z * (0.5 * y - v * r) - y) - v * _S1)


@njit(cache=True)
def _kcos(x, y):
    """cos(x + y) for |x + y| <= ~pi/4 (k_cos.c)."""
    z = x * x
    w = z * z
    r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


@njit(cache=True)
def _reduce(x):
    """``(n mod 4, y0, y1)`` with ``x = n pi/2 + y0 + y1``, ``|y0 + y1| <~ pi/4``
    (e_rem_pio2.c's medium case: a further round only where leading digits cancelled)."""
    fn = math.floor(x * _INVPIO2 + 0.5)
    r = x - fn * _PIO2_1  # exact: fn has at most 20 bits, _PIO2_1 33
    w = fn * _PIO2_1T
    y0 = r - w
    ex = math.frexp(x)[1]
    if ex - math.frexp(y0)[1] > 16:  # second round, good to 118 bits
        t = r
        w = fn * _PIO2_2
        r = t - w
        w = fn * _PIO2_2T - ((t - r) - w)
        y0 = r - w
        if ex - math.frexp(y0)[1] > 49:  # third round, 151 bits (the second was exact)
            t = r
            w = fn * _PIO2_3
            r = t - w
            w = fn * _PIO2_3T - ((t - r) - w)
            y0 = r - w
    y1 = (r - y0) - w
    return int(fn) & 3, y0, y1


@njit(cache=True)
def sin(x):
    """``sin(x)``, x in rad (float64)."""
    if abs(x) <= _PIO4:
        return _ksin(x, 0.0)
    if not abs(x) < _REDUCE_BELOW:  # also NaN and inf
        return math.nan
    n, y0, y1 = _reduce(x)
    if n == 0:
        return _ksin(y0, y1)
    if n == 1:
        return _kcos(y0, y1)
    if n == 2:
        return -_ksin(y0, y1)
    return -_kcos(y0, y1)


@njit(cache=True)
def cos(x):
    """``cos(x)``, x in rad (float64)."""
    if abs(x) <= _PIO4:
        return _kcos(x, 0.0)
    if not abs(x) < _REDUCE_BELOW:
        return math.nan
    n, y0, y1 = _reduce(x)
    if n == 0:
        return _kcos(y0, y1)
    if n == 1:
        return -_ksin(y0, y1)
    if n == 2:
        return -_kcos(y0, y1)
    return _ksin(y0, y1)


@njit(cache=True)
def exp(x):
    """``exp(x)`` (float64; e_exp.c: ``x = k ln2 + r``, a rational approximation on r)."""
    if x != x:
        return x
    if x > _EXP_OVER:
        return math.inf
    if x < _EXP_UNDER:
        return 0.0
    if abs(x) < 3.725290298461914e-09:  # 2^-28: 1 + x is exp(x) rounded
        return 1.0 + x
    k = 0
    hi, lo = x, 0.0
    if abs(x) > 0.5 * _LN2_HI:
        k = int(_INVLN2 * x + (0.5 if x > 0 else -0.5))
        hi = x - k * _LN2_HI  # exact: _LN2_HI has 32 bits, |k| < 1100
        lo = k * _LN2_LO
        x = hi - lo
    t = x * x
    c = x - t * (_P1 + t * (_P2 + t * (_P3 + t * (_P4 + t * _P5))))
    if k == 0:
        return 1.0 - ((x * c) / (c - 2.0) - x)
    y = 1.0 - ((lo - (x * c) / (2.0 - c)) - hi)
    return math.ldexp(y, k)  # exact scaling by 2^k (rounded once if subnormal)


_ATANHI = (4.63647609000806093515e-01, 7.85398163397448278999e-01,
           9.82793723247329054082e-01, 1.57079632679489655800e+00)
_ATANLO = (2.26987774529616870924e-17, 3.06161699786838301793e-17,
           1.39033110312309984516e-17, 6.12323399573676603587e-17)
_AT = (3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01,
       -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02,
       6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02,
       -3.65315727442169155270e-02, 1.62858201153657823623e-02)
_AT0, _AT1, _AT2, _AT3, _AT4, _AT5, _AT6, _AT7, _AT8, _AT9, _AT10 = _AT
_PI, _PI_LO = 3.1415926535897931160e+00, 1.2246467991473531772e-16
_PI_O_2, _PI_O_4 = 1.5707963267948965580e+00, 7.8539816339744827900e-01


@njit(cache=True)
def _atan(x):
    """``atan(x)`` in rad for finite x (s_atan.c: one of four breakpoints, a polynomial)."""
    ax = abs(x)
    if ax >= 7.378697629483821e+19:  # 2^66
        z = _ATANHI[3] + _ATANLO[3]
        return -z if x < 0 else z
    if ax < 0.4375:
        if ax < 7.450580596923828e-09:  # 2^-27
            return x
        k, t = -1, x
    elif ax < 0.6875:
        k, t = 0, (2.0 * ax - 1.0) / (2.0 + ax)
    elif ax < 1.1875:
        k, t = 1, (ax - 1.0) / (ax + 1.0)
    elif ax < 2.4375:
        k, t = 2, (ax - 1.5) / (1.0 + 1.5 * ax)
    else:
        k, t = 3, -1.0 / ax
    z = t * t
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    if k < 0:
        return t - t * (s1 + s2)
    z = _ATANHI[k] - ((t * (s1 + s2) - _ATANLO[k]) - t)
    return -z if x < 0 else z


@njit(cache=True)
def atan2(y, x):
    """``atan2(y, x)`` in rad, in (-pi, pi] (e_atan2.c, its signed zeros and infinities)."""
    if x != x or y != y:
        return x + y
    if x == 1.0:
        return _atan(y)
    m = (1 if math.copysign(1.0, y) < 0 else 0) + (2 if math.copysign(1.0, x) < 0 else 0)
    if y == 0.0:
        return y if m < 2 else (_PI if m == 2 else -_PI)
    if x == 0.0:
        return -_PI_O_2 if y < 0 else _PI_O_2
    if math.isinf(x):
        if math.isinf(y):
            z = 3.0 * _PI_O_4 if m >= 2 else _PI_O_4
        else:
            z = _PI if m >= 2 else 0.0
        return -z if m & 1 else z
    if math.isinf(y):
        return -_PI_O_2 if y < 0 else _PI_O_2
    k = math.frexp(y)[1] - math.frexp(x)[1]  # the exponents' difference
    if k > 60:
        z = _PI_O_2 + 0.5 * _PI_LO
        m &= 1
    elif x < 0 and k < -60:
        z = 0.0
    else:
        z = _atan(abs(y / x))
    if m == 0:
        return z
    if m == 1:
        return -z
    if m == 2:
        return _PI - (z - _PI_LO)
    return (z - _PI_LO) - _PI
