"""Training speed: learner-updates per second, one learning step per environment step.

All four use the paper's network (2 -> 180 -> 180 -> 180 -> out), batch 100, Adam 1e-4,
gamma 0.95, replay 10000 and a target copy every 200 learning steps:

(a) MADQN (stacked learners, madqn.run.train) on the CC plant;
(b) the textbook loop: two nn.Sequential, two torch.optim.Adam, autograd, one forward each;
(c) Stable-Baselines3 DQN (train_freq=1, gradient_steps=1) on
    gymnasium.make("madqn/ContinuumTracking-v0", plant="cc");
(d) the limit: only the stacked update math for two learners (no env, no replay sampling,
    no Python control flow beyond the loop);
(e) stacked learners: ``StackedDQN.learn`` (replay sampling, TD target, forward, backward,
    Adam, target copy) for N = 2, 12, 36 learners in one stack (a stage's conditions x
    seeds x agents), against ``sgemm_gflops``, a 1024^3 fp32 matmul on one thread
    sustained for a second in each round of the same run, and ``update_shape_gflops``,
    the update's own batched 100x180x180 product, measured the same way.

A learner-update is one gradient step of one learner (MADQN: two per env step; SB3: one).
``update_gflops`` = learner-updates/s of (e) at the largest N x the FLOP of one update,
``madqn.agents.qnet.flop_per_update``: ``2 B (3 sum_l in_l out_l + sum_{l>1} in_l out_l)``
(eval forward, target forward, eval backward: weight gradients of every layer and input
gradients of all but the first), 52.6 MFLOP for 2-180-180-180-4 at B = 100.
Usage: python benchmarks/train_speed.py [--threads 1] [--steps 400] [--rounds 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch
from torch import nn

from madqn.agents import MADQN
from madqn.agents.dqn import DQNConfig, StackedDQN
from madqn.agents.qnet import flop_per_update
from madqn.robot.cc import CCPlant
from madqn.run import run_episodes
from madqn.task import ACTIONS_MM, Termination, agent_rewards

TARGET_MM = np.array([10.0, -10.0])
WARMUP = 100  # env steps before timing: the buffer holds one batch, learning has started


def madqn_rate(n_seeds: int, steps: int) -> float:
    """(a): learner-updates/s of MADQN with ``n_seeds`` seeds in one pass."""
    ctrl = MADQN(n_seeds=n_seeds, seed=0)
    plants = [CCPlant() for _ in range(n_seeds)]
    run_episodes(plants, ctrl, TARGET_MM, 1, max_steps=WARMUP + 1, progress=False)
    before = ctrl.core.learn_steps.sum()
    t0 = time.perf_counter()
    run_episodes(plants, ctrl, TARGET_MM, 1, max_steps=steps, progress=False)
    return float(ctrl.core.learn_steps.sum() - before) / (time.perf_counter() - t0)


def _mlp(n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(2, 180), nn.ReLU(), nn.Linear(180, 180), nn.ReLU(),
                         nn.Linear(180, 180), nn.ReLU(), nn.Linear(180, n_out))


def textbook_rate(steps: int, seed: int = 0) -> float:
    """(b): two independent DQN agents written the usual way, on the CC plant."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    cfg = DQNConfig()
    nets = [_mlp(4) for _ in range(2)]
    targets = [_mlp(4) for _ in range(2)]
    for t, q in zip(targets, nets, strict=True):
        t.load_state_dict(q.state_dict())
    opts = [torch.optim.Adam(q.parameters(), lr=cfg.lr) for q in nets]
    cap = cfg.buffer_size
    buf_s, buf_s2 = np.zeros((cap, 2), np.float32), np.zeros((cap, 2), np.float32)
    buf_a, buf_r = np.zeros((cap, 2), np.int64), np.zeros((cap, 2), np.float32)
    buf_d = np.zeros(cap, np.float32)
    plant, term, eps = CCPlant(), Termination(1), 1.0
    tip = plant.reset(seed).tip_mm[:2]
    n_stored, n_updates, t0 = 0, 0, None
    for step in range(WARMUP + steps):
        if step == WARMUP:
            t0 = time.perf_counter()
        delta = TARGET_MM - tip
        x = torch.as_tensor(delta, dtype=torch.float32)
        idx = np.empty(2, np.int64)
        for i in range(2):
            with torch.no_grad():
                idx[i] = int(nets[i](x).argmax())
            if rng.random() < eps:
                idx[i] = rng.integers(4)
        eps = max(eps * cfg.eps_decay, cfg.eps_min)
        tip = plant.step(ACTIONS_MM[idx]).tip_mm[:2]
        delta2 = TARGET_MM - tip
        r = agent_rewards(delta, delta2)
        done, trunc = term.update(np.array([np.hypot(*delta2)]))
        j = n_stored % cap
        buf_s[j], buf_a[j], buf_r[j], buf_s2[j], buf_d[j] = delta, idx, r, delta2, done[0]
        n_stored += 1
        if done[0] or trunc[0]:
            tip = plant.home().tip_mm[:2]
            term.reset()
        if n_stored < cfg.batch_size:
            continue
        for i in range(2):
            b = rng.integers(0, min(n_stored, cap), cfg.batch_size)
            s, s2 = torch.from_numpy(buf_s[b]), torch.from_numpy(buf_s2[b])
            with torch.no_grad():
                q_next = targets[i](s2).max(dim=1).values
                y = torch.from_numpy(buf_r[b, i]) + cfg.gamma * (
                    1 - torch.from_numpy(buf_d[b])) * q_next
            q = nets[i](s).gather(1, torch.from_numpy(buf_a[b, i:i + 1])).squeeze(1)
            loss = nn.functional.mse_loss(q, y)
            opts[i].zero_grad()
            loss.backward()
            opts[i].step()
            n_updates += step >= WARMUP
            if n_updates and n_updates % cfg.target_update_steps == 0:
                targets[i].load_state_dict(nets[i].state_dict())
    return n_updates / (time.perf_counter() - t0)


def sb3_rate(steps: int) -> float:
    """(c): Stable-Baselines3 DQN on the project's gymnasium env."""
    import gymnasium
    from stable_baselines3 import DQN

    import madqn  # noqa: F401  (registers the env)

    env = gymnasium.make("madqn/ContinuumTracking-v0", plant="cc")
    model = DQN("MlpPolicy", env, learning_rate=1e-4, buffer_size=10_000,
                learning_starts=WARMUP, batch_size=100, gamma=0.95, train_freq=1,
                gradient_steps=1, target_update_interval=200, exploration_fraction=1.0,
                policy_kwargs={"net_arch": [180, 180, 180]}, seed=0, device="cpu", verbose=0)
    model.learn(WARMUP + 1)
    before = model._n_updates
    t0 = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return (model._n_updates - before) / (time.perf_counter() - t0)


def limit_rate(iters: int) -> float:
    """(d): the stacked update math alone for two learners on fixed minibatches."""
    core = StackedDQN(4, 2, [(0, 0), (0, 1)], DQNConfig())
    gen = torch.Generator().manual_seed(0)
    n, b = 2, core.cfg.batch_size
    s, s2 = torch.randn(n, b, 2, generator=gen) * 10, torch.randn(n, b, 2, generator=gen) * 10
    a, r = torch.randint(0, 4, (n, b), generator=gen), torch.randn(n, b, generator=gen)
    term, mask = torch.zeros(n, b), torch.ones(n, dtype=torch.bool)
    grad = torch.zeros_like(core.net.flat)
    t0 = time.perf_counter()
    with torch.no_grad():
        for _ in range(iters):
            y = r + core.cfg.gamma * (1 - term) * core.net.forward(s2, core.target).max(2).values
            q_all, inputs = core.net.forward_cache(s)
            d_q = (q_all.gather(2, a.unsqueeze(2)).squeeze(2) - y) * (2.0 / b)
            grad_out = torch.zeros_like(q_all).scatter_(2, a.unsqueeze(2), d_q.unsqueeze(2))
            core.net.backward(inputs, grad_out, grad)
            core.opt.step(grad, mask)
    return n * iters / (time.perf_counter() - t0)


def _sustained_gflops(run, flop: float, seconds: float) -> float:
    """GFLOP/s of ``run`` repeated for about ``seconds`` on one thread (after one warm-up
    call): the same kind of average as an update rate, not the best of a few short calls,
    which on this shared machine catches brief fast spells (64 against 91 GFLOP/s)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    run()
    count, t0 = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - t0) < seconds:
        run()
        count += 1
    torch.set_num_threads(threads)
    return flop * count / elapsed / 1e9


def sgemm_gflops(n: int = 1024, seconds: float = 1.0) -> float:
    """Sustained rate of an ``n^3`` fp32 matmul on one thread, GFLOP/s."""
    a, b, out = torch.randn(n, n), torch.randn(n, n), torch.empty(n, n)
    return _sustained_gflops(lambda: torch.mm(a, b, out=out), 2 * n**3, seconds)


def update_shape_gflops(n_learners: int = 12, seconds: float = 1.0) -> float:
    """Sustained rate of the update's own products: ``(N, 100, 180) @ (N, 180, 180)``."""
    batch, width = DQNConfig().batch_size, DQNConfig().hidden[0]
    x, w = torch.randn(n_learners, batch, width), torch.randn(n_learners, width, width)
    out = torch.empty(n_learners, batch, width)
    return _sustained_gflops(lambda: torch.bmm(x, w, out=out),
                             2 * n_learners * batch * width**2, seconds)


def stacked_rate(n_learners: int, iters: int) -> float:
    """(e): learner-updates/s of ``StackedDQN.learn`` with ``n_learners`` stacked."""
    cfg = DQNConfig()
    core = StackedDQN(4, 2, [(k // 2, k % 2) for k in range(n_learners)], cfg)
    rng = np.random.default_rng(0)
    active = np.ones(n_learners, bool)
    for _ in range(cfg.learning_starts):
        s = rng.normal(size=(n_learners, 2)) * 10
        core.store(s, rng.integers(0, 4, n_learners), rng.normal(size=n_learners),
                   s + rng.normal(size=(n_learners, 2)), np.zeros(n_learners), active)
    core.learn(active)
    t0 = time.perf_counter()
    for _ in range(iters):
        core.learn(active)
    return n_learners * iters / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    ap.add_argument("--steps", type=int, default=400, help="timed env steps for a, b, c")
    ap.add_argument("--rounds", type=int, default=3,
                    help="interleaved rounds; the best rate of each is kept (shared CPUs)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 8, 32])
    ap.add_argument("--learners", type=int, nargs="+", default=[2, 12, 36],
                    help="stacked learner counts for (e)")
    ap.add_argument("--json", action="store_true", help="print one JSON object last")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)

    runs = {"madqn_updates_per_s": lambda: madqn_rate(1, args.steps),
            "textbook_updates_per_s": lambda: textbook_rate(args.steps),
            "sb3_updates_per_s": lambda: sb3_rate(args.steps),
            "limit_updates_per_s": lambda: limit_rate(args.steps)}
    # fewer env steps for many seeds: the cost per step grows with S
    runs.update({f"S={s}": (lambda s=s: madqn_rate(s, max(30, args.steps // s)))
                 for s in args.seeds})
    runs.update({f"N={n}": (lambda n=n: stacked_rate(n, max(10, 4 * args.steps // n)))
                 for n in args.learners})
    runs["sgemm_gflops"] = sgemm_gflops
    runs["shape_gflops"] = update_shape_gflops
    best = dict.fromkeys(runs, 0.0)
    for _ in range(args.rounds):
        for name, run in runs.items():
            best[name] = max(best[name], run())
    sgemm, shape = best.pop("sgemm_gflops"), best.pop("shape_gflops")
    rates = {k: v for k, v in best.items() if not k.startswith(("S=", "N="))}
    scaling = {k[2:]: v for k, v in best.items() if k.startswith("S=")}
    stacked = {k[2:]: v for k, v in best.items() if k.startswith("N=")}
    flop = flop_per_update((2, *DQNConfig().hidden, len(ACTIONS_MM)), DQNConfig().batch_size)
    gflops = {n: v * flop / 1e9 for n, v in stacked.items()}
    top = str(max(args.learners))
    a = rates["madqn_updates_per_s"]
    print(f"torch threads: {args.threads}")
    for name, v in rates.items():
        print(f"{name:>24}: {v:9.1f} learner-updates/s")
    print(f"a/b (vs textbook): {a / rates['textbook_updates_per_s']:.2f}   "
          f"a/c (vs SB3): {a / rates['sb3_updates_per_s']:.2f}   "
          f"a/d (vs limit): {a / rates['limit_updates_per_s']:.2f}")
    for s, v in scaling.items():
        print(f"S={s:>3} seeds in one pass: {v:9.1f} learner-updates/s "
              f"({v / scaling[str(args.seeds[0])]:.2f}x S={args.seeds[0]})")
    print(f"sgemm (1024^3, one thread, sustained 1 s): {sgemm:.1f} GFLOP/s; the update's "
          f"own product (12 x 100x180x180 bmm): {shape:.1f} GFLOP/s ({shape / sgemm:.2f} of "
          f"sgemm); one update {flop / 1e6:.1f} MFLOP")
    for n, v in stacked.items():
        print(f"N={n:>3} stacked learners: {v:9.1f} learner-updates/s = {gflops[n]:.1f} GFLOP/s "
              f"({gflops[n] / sgemm:.2f} of sgemm, {v / rates['sb3_updates_per_s']:.2f}x SB3)")
    if args.json:
        print(json.dumps({**rates, "threads": args.threads, "seeds_scaling": scaling,
                          "stacked_updates_per_s": stacked, "sgemm_gflops": sgemm,
                          "update_shape_gflops": shape,
                          "update_gflops": gflops[top], "update_gflops_by_learners": gflops,
                          "update_over_sgemm": gflops[top] / sgemm,
                          "stacked_over_sb3": stacked[top] / rates["sb3_updates_per_s"],
                          "flop_per_update": flop}))


if __name__ == "__main__":
    main()
