"""madqn.kernels.libm and madqn.kernels.small: fdlibm's scalar results (cos, sin, exp,
atan2) and the C library's (hypot), element by element, whatever the shape; a 2x2 solve in
written-out IEEE arithmetic."""

import ctypes
import ctypes.util
import math

import numpy as np
import pytest

from madqn.kernels import fdlibm, libm
from madqn.kernels.small import solve2

C = ctypes.CDLL(ctypes.util.find_library("m"))
C.hypot.restype = ctypes.c_double
C.hypot.argtypes = [ctypes.c_double] * 2

RNG = np.random.default_rng(0)
X = RNG.uniform(-7.0, 7.0, size=(3, 5, 7))  # 105 values: every SIMD width's tail
Y = RNG.uniform(-7.0, 7.0, size=(3, 5, 7))


@pytest.mark.parametrize("name, scalar", [("cos", fdlibm.cos), ("sin", fdlibm.sin),
                                          ("exp", fdlibm.exp)])
def test_unary_is_fdlibm_per_element(name, scalar):
    got = getattr(libm, name)(X)
    assert got.shape == X.shape and got.dtype == np.float64
    want = np.array([scalar(v) for v in X.ravel()]).reshape(X.shape)
    assert got.tobytes() == want.tobytes()
    one = getattr(libm, name)(1.25)
    assert isinstance(one, np.float64) and one == scalar(1.25)


def test_hypot_is_the_c_librarys_not_cpythons():
    """CPython's math.hypot has its own algorithm; the kernel calls libm's, as numpy's
    baseline loop does, scalars included."""
    x, y = RNG.uniform(-7.0, 7.0, 2000), RNG.uniform(-7.0, 7.0, 2000)
    want = np.array([C.hypot(a, b) for a, b in zip(x, y, strict=True)])
    assert libm.hypot(x, y).tobytes() == want.tobytes()
    assert all(libm.hypot(a, b) == C.hypot(a, b) for a, b in zip(x[:50], y[:50], strict=True))


@pytest.mark.parametrize("name, scalar", [("arctan2", fdlibm.atan2), ("hypot", C.hypot)])
def test_binary_is_scalar_per_element_and_broadcasts(name, scalar):
    got = getattr(libm, name)(X, Y)
    want = np.array([scalar(a, b) for a, b in zip(X.ravel(), Y.ravel(), strict=True)])
    assert got.tobytes() == want.reshape(X.shape).tobytes()
    row = getattr(libm, name)(X[0], 2.0)  # a scalar broadcasts
    assert row.tobytes() == np.array([[scalar(a, 2.0) for a in r] for r in X[0]]).tobytes()


def test_non_contiguous_input():
    view = X[:, ::2, 1::3]
    assert libm.cos(view).tobytes() == np.array(
        [fdlibm.cos(v) for v in view.ravel()]).reshape(view.shape).tobytes()


def test_norm3_order_and_shape():
    assert libm.norm3([3.0, 4.0, 12.0]) == 13.0
    v = np.array([0.1, 0.2, 0.3])
    assert libm.norm3(v) == math.sqrt(0.1 * 0.1 + 0.2 * 0.2 + 0.3 * 0.3)
    with pytest.raises(ValueError, match="3-vector"):
        libm.norm3([1.0, 2.0])


def test_solve2_exact_and_batched():
    x0, x1 = solve2(2.0, 1.0, 1.0, 3.0, 5.0, 10.0)  # x = (1, 3)
    assert (x0, x1) == (1.0, 3.0)
    a = RNG.normal(size=(4, 50)) + np.array([3.0, 0.0, 0.0, 3.0])[:, None]
    b = RNG.normal(size=(2, 50))
    x0, x1 = solve2(*a, *b)
    ref = np.linalg.solve(a.T.reshape(50, 2, 2), b.T[..., None])[..., 0]
    np.testing.assert_allclose(np.stack([x0, x1], -1), ref, rtol=1e-12, atol=1e-12)
    d = a[0] * a[3] - a[1] * a[2]
    assert x0.tobytes() == ((b[0] * a[3] - a[1] * b[1]) / d).tobytes()
