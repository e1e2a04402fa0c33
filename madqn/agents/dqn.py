"""N independent DQN learners in one module (paper Section II-C, Algorithm 1, Table 1).

Each learner has an evaluate network, a target network, a replay buffer, an epsilon and
random generators of its own. They are stacked only for speed: one batched forward,
one backward of a sum of per-learner losses, one Adam step over stacked tensors. A
learner that is not active in a round (its seed has finished) is masked out of every
update and stays bit-identical, Adam moments included.

Seeding: learner ``k`` is built from an entropy tuple (e.g. ``(seed, agent)``); a
``numpy.random.SeedSequence`` of it spawns the torch init seed, the exploration generator
and the replay-sampling generator, so a learner's whole run depends only on its tuple.

:class:`HeadsDQN` is the same core with its outputs split into heads that act together
(the single agent's ``actions="heads"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
import torch
from numba import njit

from madqn.agents.adam import StackedAdam
from madqn.agents.qnet import StackedMLP, row_runs
from madqn.agents.replay import StackedReplay

LOSSES = ("mse", "huber")


@njit(cache=True)
def td_loss(diff: np.ndarray, ready: np.ndarray, huber: bool) -> float:
    """Mean over the ``ready`` learners of each one's loss: the batch mean of the squared
    (or smooth-L1, beta 1) TD error, summed over the heads. diff ``(N, B, H)`` float32;
    every sum in index order, in float32 as aten's, the mean over learners in float64."""
    n, rows, heads = diff.shape
    total, count = 0.0, 0
    for k in range(n):
        if not ready[k]:
            continue
        per = np.float32(0)
        for h in range(heads):
            acc = np.float32(0)
            for r in range(rows):
                d = diff[k, r, h]
                z = abs(d)
                acc += (np.float32(0.5) * z * z if z < 1 else z - np.float32(0.5)) if huber \
                    else d * d
            per += acc / np.float32(rows)
        total += per
        count += 1
    return total / count


@dataclass(frozen=True)
class DQNConfig:
    """Every DQN hyperparameter; the defaults are the paper's (Table 1, Section III)."""

    hidden: tuple[int, ...] = (180, 180, 180)  # three hidden layers of 180, ReLU
    gamma: float = 0.95  # discount factor
    lr: float = 1e-4  # Adam learning rate
    batch_size: int = 100  # minibatch per learning step
    buffer_size: int = 10_000  # replay capacity per learner
    target_update_steps: int = 200  # learning steps between target copies
    eps_start: float = 1.0  # initial epsilon
    eps_decay: float = 0.9995  # epsilon multiplied by this every exploring step
    eps_min: float = 0.01  # epsilon floor
    learning_starts: int = 100  # transitions stored before a learner starts learning
    double_dqn: bool = False  # option: Double DQN target (off in the paper)
    loss: str = "mse"  # "mse" is Eq. (4); "huber" is an option
    adam_eps: float = 1e-8  # Adam denominator epsilon (torch default)

    def __post_init__(self):
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if self.loss not in LOSSES:
            raise ValueError(f"loss must be one of {LOSSES}, got {self.loss!r}")
        if not (0 <= self.gamma <= 1 and self.lr > 0 and 0 < self.eps_decay <= 1):
            raise ValueError("need 0 <= gamma <= 1, lr > 0 and 0 < eps_decay <= 1")
        if min(self.batch_size, self.buffer_size, self.target_update_steps) < 1:
            raise ValueError("batch_size, buffer_size and target_update_steps must be >= 1")
        if not (0 <= self.eps_min <= self.eps_start <= 1):
            raise ValueError("need 0 <= eps_min <= eps_start <= 1")
        if self.learning_starts < 1 or any(h < 1 for h in self.hidden):
            raise ValueError("learning_starts and hidden widths must be >= 1")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d


class StackedDQN:
    """``len(entropies)`` DQN learners with ``n_actions`` outputs and ``state_dim`` inputs."""

    def __init__(self, n_actions: int, state_dim: int, entropies: Sequence[Sequence[int]],
                 cfg: DQNConfig):
        self.cfg, self.n_actions, self.state_dim = cfg, int(n_actions), int(state_dim)
        self.n = len(entropies)
        seqs = [np.random.SeedSequence([int(e) for e in ent]).spawn(3) for ent in entropies]
        init_seeds = [int(s[0].generate_state(1, np.uint64)[0] >> 1) for s in seqs]
        self.entropies = [tuple(int(e) for e in ent) for ent in entropies]
        self.net = StackedMLP((state_dim, *cfg.hidden, n_actions), init_seeds)
        self.target = self.net.flat.clone()
        self.grad = torch.zeros_like(self.net.flat)
        self.opt = StackedAdam(self.net.flat, self.n, lr=cfg.lr, eps=cfg.adam_eps)
        self.explore_rngs = [np.random.default_rng(s[1]) for s in seqs]
        self.replay = StackedReplay(self.n, cfg.buffer_size, state_dim,
                                    [np.random.default_rng(s[2]) for s in seqs],
                                    batch_size=cfg.batch_size)
        self.epsilon = np.full(self.n, cfg.eps_start)
        self.learn_steps = np.zeros(self.n, dtype=np.int64)
        self._grad_out = torch.zeros(self.n, cfg.batch_size, self.n_actions)
        self._state = torch.empty(self.n, 1, self.state_dim)

    # -- acting ---------------------------------------------------------------------------
    def act(self, states: np.ndarray, explore: bool, active: np.ndarray) -> np.ndarray:
        """Epsilon-greedy action index per learner, ``(N,)``, for ``states`` ``(N, state_dim)``.

        Only learners in ``active`` draw random numbers and decay epsilon.
        """
        with torch.inference_mode():
            self._state.view(self.n, self.state_dim).copy_(torch.from_numpy(
                np.ascontiguousarray(states, dtype=np.float32)))
            action = self.net(self._state, tag="act")[:, 0].argmax(dim=1).numpy().copy()
        if explore:
            for k in np.flatnonzero(active):
                rng = self.explore_rngs[k]
                if rng.random() < self.epsilon[k]:
                    action[k] = rng.integers(self.n_actions)
            self.epsilon[active] = np.maximum(self.epsilon[active] * self.cfg.eps_decay,
                                              self.cfg.eps_min)
        return action

    def store(self, s, a, r, s2, terminated, active) -> None:
        """Add one transition per active learner (arrays with leading dim N)."""
        self.replay.add(np.asarray(s, np.float32), np.asarray(a, np.int64),
                        np.asarray(r, np.float32), np.asarray(s2, np.float32),
                        np.asarray(terminated, np.float32), np.asarray(active, bool))

    # -- learning -------------------------------------------------------------------------
    def learn(self, active: np.ndarray) -> float | None:
        """One gradient step for each active learner with enough data; mean loss or None."""
        cfg = self.cfg
        ready = np.asarray(active, bool) & (self.replay.size >= cfg.learning_starts)
        if not ready.any():
            return None
        # only ready learners' rows are sampled, computed and stepped: a stacked condition
        # whose run has ended (or a learner short of data) costs nothing in the update
        s, a, r, s2, term = self.replay.sample_batch(ready)
        runs = row_runs(ready)
        with torch.no_grad():
            y = self.td_targets(r, s2, term, runs)
            y = y.unsqueeze(2) if y.dim() == 2 else y  # (N, B, outputs taken per step)
            q_all, inputs = self.net.forward_cache(s, runs=runs)
            out = self._outputs(a)
            q = q_all.gather(2, out)
            diff = q - y  # element-wise: every op rounds once, on every host alike
            if cfg.loss == "mse":  # Eq. (4): mean squared TD error, summed over the heads
                d_q = diff * (2.0 / cfg.batch_size)
            else:
                d_q = diff.clamp(-1.0, 1.0) / cfg.batch_size
            grad_out = self._grad_out.zero_().scatter_(2, out, d_q)
            self._step(inputs, grad_out, ready, runs)
        # the loss's reductions in a fixed order (aten's vectorised sums are not)
        return td_loss(diff.numpy(), ready, cfg.loss == "huber")

    def _outputs(self, a: torch.Tensor) -> torch.Tensor:
        """The output each stored action took, ``(N, B, 1)`` (one per step)."""
        return a.unsqueeze(2)

    @torch.no_grad()
    def _step(self, inputs: list[torch.Tensor], grad_out: torch.Tensor, ready: np.ndarray,
              runs: list[tuple[int, int]]) -> None:
        """Backward of ``d loss / d Q`` ``grad_out``, one Adam step and the target copies
        of the ``ready`` learners."""
        self.net.backward(inputs, grad_out, self.grad, runs)
        self.opt.step(self.grad, ready)
        self.learn_steps[ready] += 1
        copy = ready & (self.learn_steps % self.cfg.target_update_steps == 0)
        if copy.all():
            self.target.copy_(self.net.flat)
        elif copy.any():
            rows = torch.from_numpy(copy)
            self.target.view(self.n, -1)[rows] = self.net.flat.view(self.n, -1)[rows]

    @torch.no_grad()
    def td_targets(self, r: torch.Tensor, s2: torch.Tensor, term: torch.Tensor,
                   runs: list[tuple[int, int]] | None = None) -> torch.Tensor:
        """``y = r + gamma (1 - term) max_a Q_target(s2, a)`` (Double DQN: the online
        argmax evaluated by the target net); r, term ``(N, B)``, s2 ``(N, B, state_dim)``.
        ``runs``: the learner rows to compute (:meth:`StackedMLP.forward`); default all."""
        q_next_target = self.net.forward(s2, self.target, tag="target", runs=runs)
        if self.cfg.double_dqn:
            a_next = self.net(s2, tag="online", runs=runs).argmax(dim=2, keepdim=True)
            q_next = q_next_target.gather(2, a_next).squeeze(2)
        else:
            q_next = q_next_target.max(dim=2).values
        # bootstrap unless the episode truly ended (the 200-step time limit bootstraps)
        return r + self.cfg.gamma * (1.0 - term) * q_next

    # -- state ----------------------------------------------------------------------------
    def get_rows(self, learners: np.ndarray) -> dict:
        """Everything learner rows ``learners`` own, as tensors and plain Python values."""
        idx = torch.as_tensor(np.asarray(learners, np.int64))
        with torch.no_grad():
            def take(flat):
                return [t[idx].clone() for t in self.net.views(flat)]
            out = {
                "params": take(self.net.flat), "target": take(self.target),
                "exp_avg": take(self.opt.exp_avg), "exp_avg_sq": take(self.opt.exp_avg_sq),
                "adam_steps": self.opt.steps[idx].clone(),
                "epsilon": torch.from_numpy(self.epsilon[learners].copy()),
                "learn_steps": torch.from_numpy(self.learn_steps[learners].copy()),
                "explore_rng": [self.explore_rngs[k].bit_generator.state for k in learners],
                "replay_rng": [self.replay.rngs[k].bit_generator.state for k in learners],
                "replay": {n: torch.from_numpy(v[learners].copy())
                           for n, v in self.replay.arrays().items()},
            }
        return out

    def set_rows(self, learners: np.ndarray, rows: dict) -> None:
        """Inverse of :meth:`get_rows`; raises ValueError on a shape mismatch."""
        learners = np.asarray(learners, np.int64)
        idx = torch.as_tensor(learners)
        groups = [(name, self.net.views(flat)) for name, flat in
                  (("params", self.net.flat), ("target", self.target),
                   ("exp_avg", self.opt.exp_avg), ("exp_avg_sq", self.opt.exp_avg_sq))]
        for name, dst in groups:
            src = rows[name]
            if len(src) != len(dst):
                raise ValueError(f"checkpoint {name!r} has {len(src)} tensors, expected {len(dst)}")
            for s, d in zip(src, dst, strict=True):
                want = (len(learners),) + tuple(d.shape[1:])
                if tuple(s.shape) != want:
                    raise ValueError(f"checkpoint {name!r} tensor shape {tuple(s.shape)}, "
                                     f"expected {want}")
        self.replay.load_arrays({n: v.numpy() for n, v in rows["replay"].items()}, learners)
        with torch.no_grad():
            for name, dst in groups:
                for s, d in zip(rows[name], dst, strict=True):
                    d[idx] = s.to(d.dtype)
        self.opt.steps[idx] = rows["adam_steps"].to(torch.int64)
        self.epsilon[learners] = rows["epsilon"].numpy()
        self.learn_steps[learners] = rows["learn_steps"].numpy()
        for k, st_e, st_r in zip(learners, rows["explore_rng"], rows["replay_rng"], strict=True):
            self.explore_rngs[k].bit_generator.state = st_e
            self.replay.rngs[k].bit_generator.state = st_r



class HeadsDQN(StackedDQN):
    """``len(entropies)`` DQN learners whose ``n_heads * head_size`` outputs are
    ``n_heads`` heads of ``head_size`` actions each: head ``h`` owns outputs
    ``h * head_size ... (h + 1) * head_size - 1`` and every step takes one action per head
    (the single agent's ``actions="heads"``: a pitch head and a yaw head).

    Acting: each head's greedy action is the argmax of its own outputs; exploring, each
    head draws its own epsilon coin (one epsilon per learner, decayed once per step).
    Learning: every head's TD error on the one reward ``r`` of the transition, with the
    target ``r + gamma (1 - term) max_{a in head h} Q_target(s', a)``, the heads' losses
    summed. The replay stores the heads' actions as one code ``sum_h a_h head_size^(H-1-h)``
    (for two heads of 4: ``4 a_pitch + a_yaw``, the joint index), see :meth:`encode`.
    """

    def __init__(self, n_heads: int, head_size: int, state_dim: int,
                 entropies: Sequence[Sequence[int]], cfg: DQNConfig):
        if n_heads < 1 or head_size < 1:
            raise ValueError("n_heads and head_size must be >= 1")
        self.n_heads, self.head_size = int(n_heads), int(head_size)
        super().__init__(self.n_heads * self.head_size, state_dim, entropies, cfg)
        h = torch.arange(self.n_heads, dtype=torch.int64)
        self._offset = h * self.head_size  # first output of each head
        self._radix = self.head_size ** (self.n_heads - 1 - h)  # code digit of each head

    def encode(self, heads: np.ndarray) -> np.ndarray:
        """Replay codes ``(N,)`` of per-head actions ``(N, n_heads)``."""
        return np.asarray(heads, np.int64) @ self._radix.numpy()

    def _outputs(self, codes: torch.Tensor) -> torch.Tensor:
        """Output index of each head's stored action, ``(N, B, n_heads)``, from codes."""
        return codes.unsqueeze(2) // self._radix % self.head_size + self._offset

    def _heads(self, q: torch.Tensor) -> torch.Tensor:
        """``(..., n_heads * head_size)`` as ``(..., n_heads, head_size)``."""
        return q.view(*q.shape[:-1], self.n_heads, self.head_size)

    def act(self, states: np.ndarray, explore: bool, active: np.ndarray) -> np.ndarray:
        """Epsilon-greedy action per learner and head, ``(N, n_heads)``."""
        with torch.inference_mode():
            self._state.view(self.n, self.state_dim).copy_(torch.from_numpy(
                np.ascontiguousarray(states, dtype=np.float32)))
            q = self._heads(self.net(self._state, tag="act")[:, 0])
            action = q.argmax(dim=2).numpy().copy()
        if explore:
            for k in np.flatnonzero(active):
                rng = self.explore_rngs[k]
                for h in range(self.n_heads):
                    if rng.random() < self.epsilon[k]:
                        action[k, h] = rng.integers(self.head_size)
            self.epsilon[active] = np.maximum(self.epsilon[active] * self.cfg.eps_decay,
                                              self.cfg.eps_min)
        return action

    @torch.no_grad()
    def td_targets(self, r: torch.Tensor, s2: torch.Tensor, term: torch.Tensor,
                   runs: list[tuple[int, int]] | None = None) -> torch.Tensor:
        """Per head ``y_h = r + gamma (1 - term) max_{a in head h} Q_target(s2, a)``
        (Double DQN: head h's online argmax evaluated by the target net), ``(N, B, H)``."""
        q_next_target = self._heads(self.net.forward(s2, self.target, tag="target", runs=runs))
        if self.cfg.double_dqn:
            online = self._heads(self.net(s2, tag="online", runs=runs))
            q_next = q_next_target.gather(3, online.argmax(dim=3, keepdim=True)).squeeze(3)
        else:
            q_next = q_next_target.max(dim=3).values
        return r.unsqueeze(2) + self.cfg.gamma * (1.0 - term).unsqueeze(2) * q_next
