"""madqn.kernels.tile (register tiles) against the fmaf chain reference at every tile edge,
and bit for bit against the row kernel it replaced at the update's shapes."""

import numpy as np
import pytest
from test_gemm import _chain

from madqn.kernels import gemm, tile

MR, V, NR = tile.MR, tile.V, tile.NV * tile.V
# rows: one, a tile and one, two tiles less one; columns: a masked part only, one vector,
# a vector and a masked part, a full tile, a tile, a vector and a masked part
EDGES = [(r, k, j) for r in (1, MR + 1, 2 * MR - 1) for k in (1, 3)
         for j in (3, V, V + 5, NR, NR + V + 3)]


@pytest.mark.parametrize("rows, n_red, n_out", EDGES)
def test_tile_is_the_fma_chain_at_the_edges(rows, n_red, n_out):
    rng = np.random.default_rng(rows * 1000 + n_red * 100 + n_out)
    x = rng.standard_normal((rows, n_red)).astype(np.float32)
    w = rng.standard_normal((n_red, n_out)).astype(np.float32)
    pad = np.full((rows, n_out + 5), np.nan, np.float32)  # lanes past the last column
    o = pad[:, :n_out]  # rows with a stride beyond their length, as the caller's views
    assert tile.chains(o, x, w) == n_out
    assert np.isnan(pad[:, n_out:]).all()  # masked stores write no other lane
    for r in range(rows):
        for j in range(n_out):
            want = _chain(zip(x[r], w[:, j], strict=True))
            assert o[r, j].tobytes() == want.tobytes(), (r, j)


# the update's products per learner: o (R, J) = x (R, K) @ w (K, J), 2-180-180-180-4, B 100
UPDATE = [(100, 180, 180), (180, 100, 180), (100, 2, 180), (100, 180, 4), (180, 100, 4),
          (100, 4, 180), (2, 100, 180)]


@pytest.mark.parametrize("rows, n_red, n_out", UPDATE)
def test_tiles_give_the_row_kernels_bits_at_the_update_shapes(rows, n_red, n_out):
    rng = np.random.default_rng(rows + n_red + n_out)
    x = rng.standard_normal((rows, n_red)).astype(np.float32)
    x[x < 0.3] = 0.0  # a ReLU's output: exact zeros, and signed ones below
    x[::7, ::5] = -0.0
    w = (rng.standard_normal((n_red, n_out)) * 1e-3).astype(np.float32)
    w[::11] *= np.float32(1e-37)  # products that round to subnormals and to signed zeros
    before, after = np.empty((rows, n_out), np.float32), np.empty((rows, n_out), np.float32)
    gemm.chains_by_rows(before, x, w)
    gemm._chains(after, x, w)
    assert np.array_equal(before.view(np.uint32), after.view(np.uint32))


def test_stacked_kernels_give_the_row_kernels_bits():
    """forward, grad_params and grad_input through a 12-learner 180x180 layer against the
    row kernel applied learner by learner."""
    rng = np.random.default_rng(46)
    n, rows, n_in, n_out = 12, 100, 180, 180
    per = n_in * n_out + n_out
    flat = (rng.standard_normal(n * per) * 0.1).astype(np.float32)
    x = np.maximum(rng.standard_normal((n, rows, n_in)), 0).astype(np.float32)
    dz = rng.standard_normal((n, rows, n_out)).astype(np.float32)
    out = np.empty((n, rows, n_out), np.float32)
    gemm.forward(flat, per, 0, n_in * n_out, x, out, 0, n, False)
    grad = np.zeros(n * per, np.float32)
    gemm.grad_params(x, dz, grad, per, 0, n_in * n_out, 0, n, np.empty((n_in, rows), np.float32))
    d_in = np.empty((n, rows, n_in), np.float32)
    gemm.grad_input(dz, flat, per, 0, x, d_in, np.empty((n_out, n_in), np.float32), 0, n)
    for i in range(n):
        w = flat[i * per:i * per + n_in * n_out].reshape(n_in, n_out)
        want = np.empty((rows, n_out), np.float32)
        gemm.chains_by_rows(want, x[i], w)
        want += flat[i * per + n_in * n_out:(i + 1) * per]
        assert np.array_equal(out[i].view(np.uint32), want.view(np.uint32))
        gw = np.empty((n_in, n_out), np.float32)
        gemm.chains_by_rows(gw, np.ascontiguousarray(x[i].T), dz[i])
        assert np.array_equal(grad[i * per:i * per + n_in * n_out].view(np.uint32),
                              gw.ravel().view(np.uint32))
        gi = np.empty((rows, n_in), np.float32)
        gemm.chains_by_rows(gi, dz[i], np.ascontiguousarray(w.T))
        gi[x[i] <= 0] = 0
        assert np.array_equal(d_in[i].view(np.uint32), gi.view(np.uint32))


@pytest.mark.parametrize("width, masked", [(8, False), (8, True), (16, False), (16, True)])
def test_a_tile_gives_the_same_bits_at_either_vector_width(width, masked):
    """An AVX2-width (8) and an AVX-512-width (16) tile, 6 rows x 2 vectors, compute the
    fmaf chain: the host's width moves no bit."""
    from numba import njit

    kernel = tile.make_tile(6, 1 if masked else 2, masked, width)
    n_out = 5 if masked else 2 * width

    @njit
    def run(o, x, w, nc):
        kernel(o.ctypes.data, x.ctypes.data, w.ctypes.data, o.shape[1], x.shape[1],
               w.shape[1], x.shape[1], nc)

    rng = np.random.default_rng(width + masked)
    x = rng.standard_normal((6, 7)).astype(np.float32)
    w = rng.standard_normal((7, n_out)).astype(np.float32)
    o = np.full((6, n_out), np.nan, np.float32)
    run(o, x, w, n_out)
    for r in range(6):
        for j in range(n_out):
            assert o[r, j].tobytes() == _chain(zip(x[r], w[:, j], strict=True)).tobytes()
