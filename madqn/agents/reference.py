"""Shielded MADQN in one file: Algorithm 1 (training) with Algorithm 2 (the shield).

The algorithm as CleanRL writes DQN: ``nn.Sequential`` Q-networks, autograd,
``torch.optim.Adam`` and one loop from top to bottom, for one seed on one plant. It is
the reading of record; the fast path (``madqn.agents.qnet``/``adam``/``dqn``/``madqn``,
``madqn.run``) stacks many learners and writes the backward and Adam out by hand for
speed, and ``tests/test_reference.py`` checks that it takes the same updates as this file.

Units: mm for positions, errors and cable increments. State of both agents:
``delta = target - measured tip``, ``(dx, dy)`` mm. Agent 0 (pitch) moves cable pair
x, agent 1 (yaw) pair y; each picks one of ``ACTIONS_MM`` per control step.
"""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn, optim

from madqn.agents.dqn import DQNConfig
from madqn.plant import Plant
from madqn.shield import ShieldConfig
from madqn.task import ACTIONS_MM, ARRIVAL_MM, HOLD_STEPS, MAX_STEPS

# -- hyperparameters: each has its one home in DQNConfig (Table 1) or ShieldConfig ------
# CFG.hidden, .gamma, .lr, .adam_eps, .batch_size, .buffer_size, .learning_starts,
# .target_update_steps, .eps_start, .eps_decay, .eps_min, .loss, .double_dqn
CFG = DQNConfig()
# SHIELD.enabled, .K_mm, .beta, .min_boundary_mm, .distance, .safe_set
SHIELD = ShieldConfig()
N_ACTIONS = len(ACTIONS_MM)  # 4 increments per agent
STATE_DIM = 2  # delta = (dx, dy), mm
PITCH, YAW = 0, 1  # agent roles: the second number of a learner's entropy (seed, role)


def q_network(sizes: tuple[int, ...], seed: int) -> nn.Sequential:
    """MLP ``sizes[0] -> ... -> sizes[-1]``, ReLU between layers: ``(B, 2) -> (B, 4)``.

    nn.Linear's default ``U(-1/sqrt(fan_in), 1/sqrt(fan_in))``, drawn weight then bias,
    layer by layer, from a ``torch.Generator`` seeded with ``seed`` alone (so a learner's
    init does not depend on the global RNG or on other learners).
    """
    gen = torch.Generator().manual_seed(seed)
    layers: list[nn.Module] = []
    for fan_in, fan_out in zip(sizes[:-1], sizes[1:], strict=True):
        lin = nn.utils.skip_init(nn.Linear, fan_in, fan_out)  # no draw from the global RNG
        bound = 1.0 / math.sqrt(fan_in)  # as nn.Linear (x**0.5 is libm's pow, by CPU)
        with torch.no_grad():
            lin.weight.copy_((torch.rand(fan_out, fan_in, generator=gen) * 2 - 1) * bound)
            lin.bias.copy_((torch.rand(fan_out, generator=gen) * 2 - 1) * bound)
        layers += [lin, nn.ReLU()]
    return nn.Sequential(*layers[:-1])  # no ReLU on the Q-values


class ReferenceLearner:
    """One DQN agent: Q-network, target network, Adam, replay buffer and epsilon.

    entropy: e.g. ``(seed, PITCH)``; a ``SeedSequence`` of it spawns the torch init
    seed, the exploration generator and the replay-sampling generator, in that order.
    """

    def __init__(self, entropy: tuple[int, ...], cfg: DQNConfig = CFG,
                 n_actions: int = N_ACTIONS, state_dim: int = STATE_DIM):
        self.cfg, self.n_actions = cfg, n_actions
        init_seq, explore_seq, replay_seq = np.random.SeedSequence(list(entropy)).spawn(3)
        torch_seed = int(init_seq.generate_state(1, np.uint64)[0] >> 1)  # manual_seed < 2^63
        sizes = (state_dim, *cfg.hidden, n_actions)
        self.q_network = q_network(sizes, torch_seed)
        self.target_network = q_network(sizes, torch_seed)  # starts as a copy
        self.optimizer = optim.Adam(self.q_network.parameters(), lr=cfg.lr, eps=cfg.adam_eps)
        self.explore_rng = np.random.default_rng(explore_seq)
        self.replay_rng = np.random.default_rng(replay_seq)
        # ring buffer of (s, a, r, s2, terminated): the oldest transition is overwritten
        n = cfg.buffer_size
        self.s, self.s2 = np.zeros((n, state_dim), np.float32), np.zeros((n, state_dim), np.float32)
        self.a, self.r = np.zeros(n, np.int64), np.zeros(n, np.float32)
        self.term = np.zeros(n, np.float32)
        self.ptr = self.size = 0
        self.epsilon = cfg.eps_start
        self.learn_steps = 0

    def act(self, state: np.ndarray, explore: bool = True) -> int:
        """Epsilon-greedy action index for ``state`` (2,) mm; exploring decays epsilon."""
        with torch.no_grad():
            q = self.q_network(torch.as_tensor(state, dtype=torch.float32))
        action = int(q.argmax())
        if explore:
            if self.explore_rng.random() < self.epsilon:
                action = int(self.explore_rng.integers(self.n_actions))
            # per exploring step (not per episode), down to the floor
            self.epsilon = max(self.epsilon * self.cfg.eps_decay, self.cfg.eps_min)
        return action

    def store(self, s, a: int, r: float, s2, terminated: bool) -> None:
        """Add one transition; ``terminated`` is a true end (arrival), not the time limit."""
        p = self.ptr
        self.s[p], self.a[p], self.r[p], self.s2[p], self.term[p] = s, a, r, s2, terminated
        self.ptr = (p + 1) % len(self.a)
        self.size = min(self.size + 1, len(self.a))

    def sample(self) -> tuple[torch.Tensor, ...]:
        """Uniform minibatch with replacement: s ``(B, 2)``, a ``(B,)``, r, s2, term."""
        i = self.replay_rng.integers(0, self.size, size=self.cfg.batch_size)
        return tuple(torch.from_numpy(x[i]) for x in (self.s, self.a, self.r, self.s2, self.term))

    def update(self, s, a, r, s2, term) -> float:
        """One gradient step on a minibatch (shapes as :meth:`sample`); returns the loss."""
        cfg = self.cfg
        with torch.no_grad():
            q_next_all = self.target_network(s2)
            if cfg.double_dqn:  # option: the online argmax, valued by the target net
                a_next = self.q_network(s2).argmax(dim=1, keepdim=True)
                q_next = q_next_all.gather(1, a_next).squeeze(1)
            else:
                q_next = q_next_all.max(dim=1).values
            # bootstrap unless the episode truly ended (the 200-step limit bootstraps)
            td_target = r + cfg.gamma * (1.0 - term) * q_next
        q = self.q_network(s).gather(1, a.unsqueeze(1)).squeeze(1)
        if cfg.loss == "mse":  # Eq. (4): mean over the batch of the squared TD error
            loss = F.mse_loss(q, td_target)
        else:
            loss = F.smooth_l1_loss(q, td_target)
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()
        self.learn_steps += 1
        if self.learn_steps % cfg.target_update_steps == 0:  # counted in learning steps
            self.target_network.load_state_dict(self.q_network.state_dict())
        return loss.item()

    def learn(self) -> float | None:
        """One update once ``learning_starts`` transitions are stored, else None."""
        if self.size < self.cfg.learning_starts:
            return None
        return self.update(*self.sample())


def shield(index: np.ndarray, delta_mm: np.ndarray, cfg: ShieldConfig = SHIELD) -> np.ndarray:
    """Algorithm 2: cable increments (2,) mm executed for chosen indices (2,) at ``delta_mm``.

    Beyond ``K`` the original set A is kept; within, A is rescaled so that its boundary
    is ``beta * distance`` (at least ``min_boundary_mm``, at most A's own), and the chosen
    index picks the action of the shrunk set.
    """
    chosen = ACTIONS_MM[index]
    if not cfg.enabled:
        return chosen
    a_max = np.max(np.abs(ACTIONS_MM))  # A's boundary
    # "adaptive to the Euclidean distance" (default), or each agent's own |delta_i|
    dist = np.full(2, np.hypot(*delta_mm)) if cfg.distance == "euclidean" else np.abs(delta_mm)
    boundary = np.clip(cfg.beta * dist, cfg.min_boundary_mm, a_max)
    unit = ACTIONS_MM / a_max if cfg.safe_set == "scaled" else np.linspace(-1.0, 1.0, N_ACTIONS)
    keep = (dist > cfg.K_mm) | (boundary >= a_max)
    return np.where(keep, chosen, unit[index] * boundary)


def train_reference(plant: Plant, target_mm, n_episodes: int, seed: int = 0,
                    cfg: DQNConfig = CFG, shield_cfg: ShieldConfig = SHIELD,
                    max_steps: int = MAX_STEPS) -> list[dict]:
    """Algorithm 1 for one seed: two agents learn online to reach ``target_mm`` (2,) mm.

    The plant is reset once with ``seed`` and sent home (straight) after each episode.
    Returns one dict per episode: ``steps``, ``final_error_mm``, ``mean_error_mm``,
    ``reward_pitch``, ``reward_yaw``, ``terminated`` (arrival held), ``epsilon`` (after).
    Termination is the default "counted" reading; the 200-step limit bootstraps.
    """
    agents = (ReferenceLearner((seed, PITCH), cfg), ReferenceLearner((seed, YAW), cfg))
    target = np.asarray(target_mm, dtype=float)
    obs = plant.reset(seed)
    episodes = []
    for _ in range(n_episodes):
        held, errors, total_reward = 0, [], np.zeros(2)
        terminated = False
        for _step in range(max_steps):
            delta = target - obs.tip_mm[:2]  # both agents see the full error
            index = np.array([agent.act(delta) for agent in agents])
            obs = plant.step(shield(index, delta, shield_cfg))  # Algorithm 2 on the choice
            next_delta = target - obs.tip_mm[:2]  # against the same target
            error = float(np.hypot(*next_delta))
            # Eqs. 1-2 per agent on its own axis: -|delta_i| + mu, mu = +1 if |delta_i|
            # shrank, -1 if it grew (the magnitude reading, an assumption: task.agent_rewards)
            reward = -np.abs(next_delta) + np.sign(np.abs(delta) - np.abs(next_delta))
            # arrival: HOLD_STEPS steps under ARRIVAL_MM within the episode ("counted")
            held += error < ARRIVAL_MM
            terminated = held >= HOLD_STEPS
            # each agent learns from its own reward, for the index it chose: the shield
            # only rescales what that index executes
            for i, agent in enumerate(agents):
                agent.store(delta, index[i], reward[i], next_delta, terminated)
                agent.learn()
            errors.append(error)
            total_reward += reward
            if terminated:
                break
        episodes.append({"steps": len(errors), "final_error_mm": errors[-1],
                         "mean_error_mm": float(np.mean(errors)),
                         "reward_pitch": float(total_reward[0]),
                         "reward_yaw": float(total_reward[1]), "terminated": bool(terminated),
                         "epsilon": agents[0].epsilon})
        obs = plant.home()
    return episodes
