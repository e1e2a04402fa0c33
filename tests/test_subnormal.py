"""The integer path of Adam's subnormal moments (madqn.agents.adam) gives the bits the
float operations give: exhaustively over every subnormal, and in the fused step against the
nine aten operations it replaces, through long runs of dead units."""

import numpy as np
import pytest
import torch
from numba import njit

from madqn.agents import adam as sn
from madqn.agents.adam import StackedAdam
from tests.test_qnet import _aten_adam_step

MANTISSAS = np.arange(1, 1 << 23, dtype=np.uint32)  # every positive subnormal


@njit
def _decay_all(bits, keep):
    out = np.empty_like(bits)
    for i in range(bits.size):
        out[i] = sn.decay_units(bits[i], keep)
    return out


@njit
def _zero_all(bits, c):
    out = np.empty(bits.size, np.bool_)
    for i in range(bits.size):
        out[i] = sn.product_is_zero(bits[i], c)
    return out


def _exact(x64: np.ndarray) -> np.ndarray:
    """float64 values that are exact results, rounded once to float32, as bits."""
    return x64.astype(np.float32).view(np.uint32)


@pytest.mark.parametrize("b1", [0.9, 0.8, 0.99, 0.5])
@pytest.mark.parametrize("sign", [0, 0x80000000])
def test_the_decay_of_every_subnormal_is_the_fma_rounded_once(b1, sign):
    w1 = np.float32(1 - b1)
    keep = sn._decay_factor(b1)
    assert keep == 1 - float(w1)
    bits = MANTISSAS | np.uint32(sign)
    m = bits.view(np.float32).astype(np.float64)
    want = _exact(m - float(w1) * m)  # exact in float64: 24-bit by 23-bit product
    got = _decay_all(bits, keep)
    assert np.array_equal(got, want)
    stuck = MANTISSAS[got & 0x7FFFFFFF == MANTISSAS]  # where the decay stops: M (1 - w1)
    assert np.all(stuck < 1 / (2 * float(w1)))  # rounds back to M, so M w1 <= 1/2


def test_the_decay_factor_is_off_where_it_would_not_be_exact():
    assert sn._decay_factor(0.999) == 0.0  # 1 - w1 needs 33 fractional bits
    assert sn._decay_factor(0.0) == 0.0  # w1 = 1: no decay to speak of
    assert sn._decay_factor(0.9) > 0


@pytest.mark.parametrize("s", [1e-4, 3.7e-4, 1e-3, 0.01, 0.5, 0.9999])
def test_a_product_is_zero_exactly_where_the_float_product_rounds_to_zero(s):
    s32 = np.float32(s)
    m = MANTISSAS.view(np.float32).astype(np.float64)
    want = _exact(m * float(s32)) == 0
    assert np.array_equal(_zero_all(MANTISSAS, float(s32)), want)
    assert want.any() or s > 0.5
    assert not _zero_all(MANTISSAS[:10], 0.0).any()  # c = 0: the shortcut is off


@pytest.mark.parametrize("lr,betas,eps", [(1e-4, (0.9, 0.999), 1e-8), (3e-3, (0.8, 0.99), 1e-8),
                                          (1e-4, (0.9, 0.999), 0.0), (2.0, (0.9, 0.999), 1e-8)])
def test_dead_units_step_as_the_aten_operations(lr, betas, eps):
    """Moments set across the subnormal range and held there by zero gradients (dead
    units) for 300 steps, beside live ones: weights and moments equal the oracle's bits."""
    n, p = 4, 4000
    rng = np.random.default_rng(7)
    mine, ref = (StackedAdam(torch.from_numpy(rng.normal(size=n * p).astype(np.float32)), n,
                             lr=lr, betas=betas, eps=eps) for _ in range(2))
    mine.params[::7] = -0.0  # signed zeros: p - (+-0) / den keeps m's sign of zero
    mine.params[1::7] = 0.0
    ref.params.copy_(mine.params)
    mantissas = np.maximum(2.0 ** rng.uniform(0, 23, n * p), 1).astype(np.uint32)  # log-uniform
    start = (mantissas | (rng.integers(0, 2, n * p, dtype=np.uint32) << 31)).view(np.float32)
    start[::3] *= np.float32(1e8)  # some normal, small moments that decay into the range
    v = np.where(rng.random(n * p) < 0.5, 0, 10.0 ** rng.uniform(-12, -2, n * p))
    for opt in (mine, ref):
        opt.exp_avg.copy_(torch.from_numpy(start))
        opt.exp_avg_sq.copy_(torch.from_numpy(v.astype(np.float32)))
    dead = rng.random(n * p) < 0.9
    saw = 0
    for i in range(300):
        g = torch.from_numpy((rng.normal(size=n * p) * 1e-3).astype(np.float32))
        g[torch.from_numpy(dead)] = 0.0
        mask = rng.random(n) < 0.8 if i % 4 else np.ones(n, bool)
        mine.step(g, mask)
        _aten_adam_step(ref, g, mask)
        m = mine.exp_avg.numpy()
        saw += int(((m != 0) & (np.abs(m) < np.finfo(np.float32).tiny)).sum())
    assert saw > n * p  # the subnormal path ran, many times
    for a, b in ((mine.params, ref.params), (mine.exp_avg, ref.exp_avg),
                 (mine.exp_avg_sq, ref.exp_avg_sq)):
        assert torch.equal(a.view(torch.int32), b.view(torch.int32))
