"""Stacked learners equal separate nn.Sequential + torch.optim.Adam, and stay independent."""

import numpy as np
import pytest
import torch
from torch import nn

from madqn.agents.adam import StackedAdam, bias_factors, power_by_squaring
from madqn.agents.qnet import StackedMLP, flop_per_update, row_runs

SIZES = (2, 180, 180, 180, 4)
torch.set_num_threads(1)  # small matmuls: one thread avoids oversubscription


def _sequential_copy(net: StackedMLP, k: int) -> nn.Sequential:
    layers = []
    for i in range(0, len(net.params), 2):
        w, b = net.params[i][k], net.params[i + 1][k, 0]
        lin = nn.Linear(w.shape[0], w.shape[1])
        with torch.no_grad():
            lin.weight.copy_(w.T)
            lin.bias.copy_(b)
        layers += [lin, nn.ReLU()]
    return nn.Sequential(*layers[:-1])


def _mse_grad(net, x, a, y):
    q_all, inputs = net.forward_cache(x)
    q = q_all.gather(2, a.unsqueeze(2)).squeeze(2)
    d_q = 2.0 * (q - y) / x.shape[1]
    grad = torch.zeros(net.numel)
    net.backward(inputs, torch.zeros_like(q_all).scatter_(2, a.unsqueeze(2), d_q.unsqueeze(2)),
                 grad)
    return grad


def test_stacked_updates_equal_separate_sequential_adam():
    n, batch, steps = 3, 100, 25
    net = StackedMLP(SIZES, seeds=[11, 12, 13])
    opt = StackedAdam(net.flat, n, lr=1e-4)  # the paper's rate
    refs = [_sequential_copy(net, k) for k in range(n)]
    ref_opts = [torch.optim.Adam(m.parameters(), lr=1e-4) for m in refs]
    gen = torch.Generator().manual_seed(0)
    for _ in range(steps):
        x = torch.randn(n, batch, 2, generator=gen) * 10
        a = torch.randint(0, 4, (n, batch), generator=gen)
        y = torch.randn(n, batch, generator=gen)
        opt.step(_mse_grad(net, x, a, y))
        for k in range(n):
            q = refs[k](x[k]).gather(1, a[k].unsqueeze(1)).squeeze(1)
            loss = nn.functional.mse_loss(q, y[k])
            ref_opts[k].zero_grad()
            loss.backward()
            ref_opts[k].step()
    for k in range(n):
        for i, p in enumerate(refs[k].parameters()):
            mine = net.params[i][k].T if i % 2 == 0 else net.params[i][k, 0]
            torch.testing.assert_close(mine, p.detach(), atol=1e-5, rtol=0)


def test_init_depends_only_on_own_seed():
    alone = StackedMLP(SIZES, seeds=[7])
    many = StackedMLP(SIZES, seeds=[3, 7, 9])
    for p1, p3 in zip(alone.params, many.params, strict=True):
        assert torch.equal(p1[0], p3[1])
    assert not torch.equal(many.params[0][0], many.params[0][1])


def test_masked_learner_is_bit_identical_and_others_move():
    n = 2
    net = StackedMLP(SIZES, seeds=[1, 2])
    opt = StackedAdam(net.flat, n, lr=1e-3)
    gen = torch.Generator().manual_seed(1)
    x, a, y = torch.randn(n, 50, 2, generator=gen), torch.randint(0, 4, (n, 50)), torch.zeros(n, 50)
    opt.step(_mse_grad(net, x, a, y))  # both learn once so the moments are non-zero
    before = [t.clone() for t in (net.flat, opt.exp_avg, opt.exp_avg_sq)]
    steps_before = opt.steps.clone()
    opt.step(_mse_grad(net, x, a, y), mask=torch.tensor([False, True]))
    for old, new in zip(before, (net.flat, opt.exp_avg, opt.exp_avg_sq), strict=True):
        o0, n0 = net.views(old)[0][0], net.views(new)[0][0]
        assert torch.equal(o0, n0)  # learner 0 untouched, bit for bit
        assert not torch.equal(net.views(old)[0][1], net.views(new)[0][1])
    assert opt.steps.tolist() == [steps_before[0].item(), steps_before[1].item() + 1]


def test_bad_sizes_raise():
    with pytest.raises(ValueError):
        StackedMLP((2,), seeds=[0])
    with pytest.raises(ValueError):
        StackedMLP(SIZES, seeds=[])
    assert np.isfinite(StackedMLP(SIZES, seeds=[0]).flat.numpy()).all()


def test_flop_per_update_counts_two_forwards_and_a_backward():
    # 2-180-180-180-4 at batch 100: 2*100*(3*65880 + 65520) FLOP
    assert flop_per_update(SIZES, 100) == 52_632_000
    assert flop_per_update((3, 5), 1) == 2 * 3 * 15


def test_row_runs_and_masked_runs_equal_one_learner_at_a_time():
    assert row_runs(np.array([True, True, False, True, False, True])) == [(0, 2), (3, 4), (5, 6)]
    assert row_runs(np.zeros(3, bool)) == []
    net = StackedMLP(SIZES, seeds=[1, 2, 3, 4])
    ref = StackedMLP(SIZES, seeds=[1, 2, 3, 4])
    opt, ref_opt = StackedAdam(net.flat, 4), StackedAdam(ref.flat, 4)
    gen = torch.Generator().manual_seed(2)
    for mask in ([True, False, True, True], [False, True, True, False], [True] * 4):
        g = torch.randn(net.numel, generator=gen)
        opt.step(g, np.array(mask))
        for k in np.flatnonzero(mask):  # the same step, one learner at a time
            ref_opt.step(g, np.arange(4) == k)
    assert torch.equal(net.flat, ref.flat) and torch.equal(opt.exp_avg_sq, ref_opt.exp_avg_sq)
    assert opt.steps.tolist() == [2, 2, 3, 2]


def _aten_adam_step(opt: StackedAdam, grad: torch.Tensor, mask: np.ndarray) -> None:
    """The nine aten operations per row run of torch.optim.Adam, with the IEEE square root
    (numpy's float32 sqrt, correctly rounded in every SIMD path) and the bias factors of
    :func:`bias_factors`: the oracle."""
    n, (b1, b2) = opt.n, opt.betas
    opt.steps += torch.from_numpy(mask.astype(np.int64))
    step_tab, bc2_tab = bias_factors(opt.lr, opt.betas, int(opt.steps.max()) + 1)
    t = opt.steps.numpy()
    step_size = torch.from_numpy(step_tab[t]).view(n, 1)
    bc2_sqrt = torch.from_numpy(bc2_tab[t]).view(n, 1)
    p, ea, eas = (x.view(n, -1) for x in (opt.params, opt.exp_avg, opt.exp_avg_sq))
    g = grad.view(n, -1)
    for lo, hi in row_runs(mask):
        r = slice(lo, hi)
        ea[r].lerp_(g[r], 1 - b1)
        eas[r].mul_(b2).addcmul_(g[r], g[r], value=1 - b2)
        denom = torch.from_numpy(np.sqrt(eas[r].numpy())).div_(bc2_sqrt[r]).add_(opt.eps)
        p[r].sub_(torch.mul(ea[r], step_size[r]).div_(denom))


@pytest.mark.parametrize("eps", [1e-8, 0.0])
def test_fused_adam_gives_the_bits_of_the_aten_operations(eps):
    # gradients over 30 decades, so moments go subnormal (the skipped square roots)
    n, p = 5, 3001
    rng = np.random.default_rng(4)
    mine, ref = (StackedAdam(torch.from_numpy(rng.normal(size=n * p).astype(np.float32)), n,
                             eps=eps) for _ in range(2))
    ref.params.copy_(mine.params)
    saw_subnormal = False
    for i in range(40):
        scale = 10.0 ** rng.uniform(-30, 0, size=n * p)
        g = torch.from_numpy((rng.normal(size=n * p) * scale).astype(np.float32))
        g[rng.random(n * p) < 0.3] = 0.0  # dead units: their v decays geometrically
        mask = rng.random(n) < 0.8 if i % 3 else np.ones(n, bool)
        mine.step(g, mask)
        _aten_adam_step(ref, g, mask)
        v = mine.exp_avg_sq.numpy()
        saw_subnormal |= bool(((v > 0) & (v < np.finfo(np.float32).tiny)).any())
    assert saw_subnormal
    for a, b in ((mine.params, ref.params), (mine.exp_avg, ref.exp_avg),
                 (mine.exp_avg_sq, ref.exp_avg_sq)):
        assert torch.equal(a.view(torch.int32), b.view(torch.int32))
    assert torch.equal(mine.steps, ref.steps)


def test_nan_gradients_propagate_as_in_aten():
    opt = StackedAdam(torch.zeros(8), 2)
    g = torch.zeros(8)
    g[3] = float("nan")
    opt.step(g)
    assert torch.isnan(opt.params[3]) and torch.isfinite(opt.params[torch.arange(8) != 3]).all()


@pytest.mark.parametrize("lr,betas", [(1e-4, (0.9, 0.999)), (3e-3, (0.8, 0.99))])
def test_bias_correction_table_is_torchs_to_the_last_bit_or_one(lr, betas):
    """The squaring's factors against aten's ``pow`` (torch.optim.Adam's bias corrections):
    the same float32 nearly always, never more than one unit of the last place apart; and
    the table is the same whatever size it is grown to."""
    opt = StackedAdam(torch.zeros(6), 3, lr=lr, betas=betas)
    t_all = np.arange(1, 30_001)
    table_step, table_bc2 = opt._factors(t_all)
    t = torch.from_numpy(t_all).to(torch.float64)
    step = (lr / (1.0 - betas[0]**t)).to(torch.float32).numpy()
    bc2 = torch.sqrt(1.0 - betas[1]**t).to(torch.float32).numpy()
    for mine, aten in ((table_step, step), (table_bc2, bc2)):
        ulps = np.abs(mine.view(np.int32) - aten.view(np.int32))
        assert ulps.max() <= 1 and (ulps == 0).mean() > 0.99
    small_step, small_bc2 = bias_factors(lr, betas, 100)
    assert np.array_equal(small_step[1:], table_step[:99])
    assert np.array_equal(small_bc2[1:], table_bc2[:99])


def test_power_by_squaring_is_exact_where_the_powers_are():
    assert power_by_squaring(0.5, np.arange(60)).tolist() == [0.5**k for k in range(60)]
    assert power_by_squaring(3.0, np.array([0, 1, 5, 20])).tolist() == [1, 3, 243, 3**20]


def test_row_runs_compute_the_same_rows_as_the_whole_stack():
    net = StackedMLP(SIZES, seeds=[5, 6, 7, 8, 9])
    gen = torch.Generator().manual_seed(3)
    x, g_out = torch.randn(5, 100, 2, generator=gen), torch.randn(5, 100, 4, generator=gen)
    full_q, inputs = net.forward_cache(x)
    full_q = full_q.clone()
    full_grad = torch.zeros(net.numel)
    net.backward(inputs, g_out, full_grad)
    runs = [(0, 2), (3, 4)]  # learners 2 and 4 left out
    q, inputs = net.forward_cache(x, tag="runs", runs=runs)
    grad = torch.full((net.numel,), 7.0)
    net.backward(inputs, g_out, grad, runs)
    rows_in, rows_out = [0, 1, 3], [2, 4]
    assert torch.equal(q[rows_in], full_q[rows_in]) and not q[rows_out].any()
    grad, full_grad = grad.view(5, -1), full_grad.view(5, -1)
    assert torch.equal(grad[rows_in], full_grad[rows_in]) and (grad[rows_out] == 7.0).all()
