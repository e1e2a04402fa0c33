"""madqn.kernels.gemm against a reference that applies C's correctly rounded ``fmaf`` in
the stated order, one output at a time; shapes with leftover rows and lanes."""

import ctypes
import ctypes.util

import numpy as np
import pytest

from madqn.kernels import gemm

LIBM = ctypes.CDLL(ctypes.util.find_library("m"))
LIBM.fmaf.restype = ctypes.c_float
LIBM.fmaf.argtypes = [ctypes.c_float] * 3


def fmaf(a, b, c) -> np.float32:
    return np.float32(LIBM.fmaf(float(a), float(b), float(c)))


def _chain(pairs) -> np.float32:
    """fmaf(a, b, acc) over the pairs in order, from 0."""
    acc = np.float32(0)
    for a, b in pairs:
        acc = fmaf(a, b, acc)
    return acc


def _layer(rng, n, rows, n_in, n_out):
    """A stacked layer laid out as StackedMLP does: weights then bias per learner."""
    per = n_in * n_out + n_out + 3  # a learner's slice holds more than this layer
    flat = (rng.standard_normal(n * per) * 0.3).astype(np.float32)
    x = rng.standard_normal((n, rows, n_in)).astype(np.float32)
    return flat, per, x


def _w(flat, per, n, n_in, n_out, w_off=0):
    return flat[n * per + w_off:n * per + w_off + n_in * n_out].reshape(n_in, n_out)


SHAPES = [(2, 7, 5, 9), (1, 4, 8, 16), (2, 9, 13, 3), (1, 1, 1, 1), (1, 12, 11, 21)]


@pytest.mark.parametrize("n, rows, n_in, n_out", SHAPES)
def test_forward_is_the_fma_chain_then_the_bias(n, rows, n_in, n_out):
    rng = np.random.default_rng(n * 100 + rows)
    flat, per, x = _layer(rng, n, rows, n_in, n_out)
    out = np.full((n, rows, n_out), np.nan, np.float32)
    b_off = n_in * n_out
    gemm.forward(flat, per, 0, b_off, x, out, 0, n, False)
    relu = np.full_like(out, np.nan)
    gemm.forward(flat, per, 0, b_off, x, relu, 0, n, True)
    for k in range(n):
        w, b = _w(flat, per, k, n_in, n_out), flat[k * per + b_off:k * per + b_off + n_out]
        for r in range(rows):
            for j in range(n_out):
                want = np.float32(_chain(zip(x[k, r], w[:, j], strict=True)) + b[j])
                assert out[k, r, j].tobytes() == want.tobytes(), (k, r, j)
    assert np.array_equal(relu, np.where(out < 0, np.float32(0), out))


@pytest.mark.parametrize("n, rows, n_in, n_out", SHAPES)
def test_grad_params_is_the_fma_chain_over_the_batch(n, rows, n_in, n_out):
    rng = np.random.default_rng(n * 10 + n_out)
    flat, per, x = _layer(rng, n, rows, n_in, n_out)
    dz = rng.standard_normal((n, rows, n_out)).astype(np.float32)
    grad = np.full(n * per, 7.0, np.float32)
    b_off = n_in * n_out
    gemm.grad_params(x, dz, grad, per, 0, b_off, 0, n, np.empty((n_in, rows), np.float32))
    for k in range(n):
        gw = _w(grad, per, k, n_in, n_out)
        for i in range(n_in):
            for j in range(n_out):
                want = _chain(zip(x[k, :, i], dz[k, :, j], strict=True))
                assert gw[i, j].tobytes() == want.tobytes(), (k, i, j)
        for j in range(n_out):
            want = np.float32(0)
            for r in range(rows):
                want = np.float32(want + dz[k, r, j])
            assert grad[k * per + b_off + j] == want
        assert (grad[k * per + b_off + n_out:(k + 1) * per] == 7.0).all()  # not its layer's


@pytest.mark.parametrize("n, rows, n_in, n_out", SHAPES)
def test_grad_input_is_the_fma_chain_over_outputs_masked(n, rows, n_in, n_out):
    rng = np.random.default_rng(rows * 7 + n_in)
    flat, per, x = _layer(rng, n, rows, n_in, n_out)
    x[x < 0.2] = 0.0  # a ReLU's output: zeros pass no gradient
    dz = rng.standard_normal((n, rows, n_out)).astype(np.float32)
    d_in = np.full((n, rows, n_in), np.nan, np.float32)
    gemm.grad_input(dz, flat, per, 0, x, d_in, np.empty((n_out, n_in), np.float32), 0, n)
    for k in range(n):
        w = _w(flat, per, k, n_in, n_out)
        for r in range(rows):
            for i in range(n_in):
                want = _chain(zip(dz[k, r], w[i], strict=True)) if x[k, r, i] > 0 else 0.0
                assert d_in[k, r, i].tobytes() == np.float32(want).tobytes(), (k, r, i)


def test_learner_range_leaves_other_rows():
    rng = np.random.default_rng(3)
    flat, per, x = _layer(rng, 3, 5, 4, 6)
    out = np.full((3, 5, 6), -9.0, np.float32)
    gemm.forward(flat, per, 0, 24, x, out, 1, 2, False)
    assert (out[0] == -9).all() and (out[2] == -9).all() and not (out[1] == -9).any()


def test_the_fma_is_fused():
    """One rounding: (1 + 2^-12)^2 - 1 - 2^-11 is 2^-24 fused, 0 rounded twice."""
    a = np.float32(1 + 2.0**-12)
    flat = np.array([a, 0.0], np.float32)  # W = (a), b = 0: out = a * x, one product
    x = np.array([[[a]]], np.float32)
    out = np.zeros((1, 1, 1), np.float32)
    gemm.forward(flat, 2, 0, 1, x, out, 0, 1, False)
    assert out[0, 0, 0] == fmaf(a, a, 0.0)
    assert fmaf(a, a, np.float32(-1 - 2.0**-11)) == np.float32(2.0**-24)
