"""The DQN core: config, epsilon schedule, TD targets, target copies, masking."""

import numpy as np
import pytest
import torch

from madqn.agents.dqn import DQNConfig, StackedDQN, td_loss

torch.set_num_threads(1)  # small matmuls: one thread avoids oversubscription


def _core(n=2, **cfg):
    return StackedDQN(4, 2, [(0, k) for k in range(n)], DQNConfig(**cfg))


def _fill(core, n_transitions, seed=0, terminated=0.0):
    """Random transitions whose reward is a fixed function of the state."""
    rng = np.random.default_rng(seed)
    n = core.n
    for _ in range(n_transitions):
        s = rng.normal(0, 5, (n, 2))
        core.store(s, rng.integers(0, 4, n), 0.3 * s[:, 0], s + 0.1,
                   np.full(n, terminated), np.ones(n, bool))


def test_paper_defaults_and_validation():
    cfg = DQNConfig()
    assert (cfg.hidden, cfg.gamma, cfg.lr, cfg.batch_size, cfg.buffer_size) == (
        (180, 180, 180), 0.95, 1e-4, 100, 10_000)
    assert (cfg.target_update_steps, cfg.eps_start, cfg.eps_decay, cfg.eps_min) == (
        200, 1.0, 0.9995, 0.01)
    for bad in ({"loss": "l1"}, {"gamma": 2.0}, {"batch_size": 0}, {"eps_min": 2.0}):
        with pytest.raises(ValueError):
            DQNConfig(**bad)


def test_epsilon_decays_per_exploring_step_to_the_floor():
    core = _core(eps_decay=0.5, eps_min=0.1)
    active = np.array([True, False])
    for _ in range(3):
        core.act(np.zeros((2, 2)), explore=True, active=active)
    assert core.epsilon[0] == pytest.approx(0.125) and core.epsilon[1] == 1.0
    for _ in range(3):
        core.act(np.zeros((2, 2)), explore=True, active=active)
    assert core.epsilon[0] == 0.1
    core.act(np.zeros((2, 2)), explore=False, active=np.ones(2, bool))
    assert core.epsilon[1] == 1.0  # greedy steps do not decay


def test_td_target_bootstraps_only_without_termination():
    core = _core(n=1)
    r = torch.tensor([[1.0, 1.0]])
    s2 = torch.tensor([[[3.0, -2.0], [3.0, -2.0]]])
    y = core.td_targets(r, s2, torch.tensor([[1.0, 0.0]]))
    q_max = core.net.forward(s2, core.target).max(dim=2).values[0, 1]
    assert y[0, 0].item() == 1.0
    assert y[0, 1].item() == pytest.approx(1.0 + 0.95 * q_max.item())


def test_target_copied_every_200_learning_steps():
    core = _core(n=1, target_update_steps=200, hidden=(32, 32))
    _fill(core, 150)
    start = core.target.clone()
    for _ in range(199):
        core.learn(np.ones(1, bool))
    assert torch.equal(core.target, start) and not torch.equal(core.net.flat, start)
    core.learn(np.ones(1, bool))
    assert torch.equal(core.target, core.net.flat)


def test_learning_waits_for_a_batch_and_idle_learner_stays_identical():
    core = _core(n=2)
    _fill(core, 50)
    assert core.learn(np.ones(2, bool)) is None
    _fill(core, 60, seed=1)
    core.learn(np.ones(2, bool))
    rows0 = core.get_rows(np.array([0]))
    loss = core.learn(np.array([False, True]))
    assert loss is not None
    after = core.get_rows(np.array([0]))
    for key in ("params", "target", "exp_avg", "exp_avg_sq"):
        for a, b in zip(rows0[key], after[key], strict=True):
            assert torch.equal(a, b)
    assert after["replay_rng"] == rows0["replay_rng"]
    assert core.learn_steps.tolist() == [1, 2]


@pytest.mark.parametrize("opts", [{"double_dqn": True}, {"loss": "huber"}])
def test_options_learn_a_fixed_target(opts):
    core = _core(n=1, lr=1e-3, hidden=(64, 64), **opts)
    _fill(core, 200, terminated=1.0)  # y = r exactly: a regression problem
    losses = [core.learn(np.ones(1, bool)) for _ in range(400)]
    assert np.mean(losses[-20:]) < 0.2 * np.mean(losses[:20])


def test_stacked_sets_learn_exactly_as_apart():
    cfg = dict(hidden=(32, 32), learning_starts=20, target_update_steps=5)
    a = StackedDQN(4, 2, [(0, 0), (0, 1)], DQNConfig(**cfg))
    b = StackedDQN(4, 2, [(1, 0)], DQNConfig(**cfg))
    _fill(a, 25), _fill(b, 25, seed=1)
    # e.g. two conditions of a stage in one pass (as Controller.stack joins them)
    both = StackedDQN(4, 2, a.entropies + b.entropies, DQNConfig(**cfg))
    both.set_rows(np.arange(2), a.get_rows(np.arange(2)))
    both.set_rows(np.arange(2, 3), b.get_rows(np.arange(1)))
    rng = np.random.default_rng(3)
    for _ in range(12):
        active = rng.random(3) < 0.7
        s = rng.normal(0, 5, (3, 2))
        acts = both.act(s, True, active)
        assert acts[:2].tolist() == a.act(s[:2], True, active[:2]).tolist()
        assert acts[2] == b.act(s[2:], True, active[2:])[0]
        for core, rows in ((both, slice(0, 3)), (a, slice(0, 2)), (b, slice(2, 3))):
            core.store(s[rows], acts[rows], s[rows, 0], s[rows] + 1, np.zeros(3)[rows],
                       active[rows])
            core.learn(active[rows])
    for key in ("params", "target", "exp_avg_sq"):
        mine, ref = both.get_rows(np.arange(3))[key], a.get_rows(np.arange(2))[key]
        for m, r, o in zip(mine, ref, b.get_rows(np.arange(1))[key], strict=True):
            assert torch.equal(m[:2], r) and torch.equal(m[2:], o)


@pytest.mark.parametrize("huber", [False, True])
def test_td_loss_is_aten_s_loss_in_a_fixed_order(huber):
    gen = torch.Generator().manual_seed(5)
    diff = torch.randn(4, 100, 2, generator=gen) * 1.5
    ready = np.array([True, False, True, True])
    if huber:
        per = torch.nn.functional.smooth_l1_loss(diff, torch.zeros_like(diff),
                                                 reduction="none")
    else:
        per = diff**2
    want = per.mean(dim=1).sum(dim=1)[torch.from_numpy(ready)].double().mean().item()
    got = td_loss(diff.numpy(), ready, huber)
    assert got == pytest.approx(want, rel=1e-6)
    # the order is the index order: learner 0's loss alone, summed row by row in float32
    acc = np.float32(0)
    for r in range(100):
        d = diff.numpy()[0, r, 0]
        acc += (np.float32(0.5) * d * d if abs(d) < 1 else abs(d) - np.float32(0.5)) \
            if huber else d * d
    alone = td_loss(diff.numpy()[:, :, :1], np.array([True, False, False, False]), huber)
    assert alone == float(acc / np.float32(100))
