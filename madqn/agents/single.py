"""Single-agent DQN baseline: one learner per seed over the 16 joint actions.

The paper uses "the same neural network" with 240 hidden nodes per layer. Its reward is
not specified; the sum of the two agents' rewards is used (assumption). Joint index ``k``
is the pair of per-agent indices ``(k // 4, k % 4)`` (``madqn.task.joint_actions``), so
``act`` answers per-agent indices like MADQN and the shield applies unchanged.
"""

from __future__ import annotations

import numpy as np

from madqn.agents.madqn import MADQN
from madqn.task import ACTIONS_MM, joint_actions


class SingleDQN(MADQN):
    """One DQN learner per seed. ``hyper``: any DQNConfig field (hidden defaults to 240)."""

    kind = "dqn"
    n_agents = 1
    n_actions = len(joint_actions())
    defaults = {"hidden": (240, 240, 240)}

    def _roles(self) -> tuple[int, ...]:
        return (2,)  # distinct from MADQN's pitch (0) and yaw (1) streams

    def act(self, delta_mm, q_mm=None, explore=True, active=None) -> np.ndarray:
        d = self._check_delta(delta_mm)
        k = self.core.act(d, explore, self._active(active))
        n = len(ACTIONS_MM)
        return np.stack([k // n, k % n], axis=1)

    def observe(self, delta_mm, idx, rewards, next_delta_mm, terminated, active) -> None:
        idx = np.asarray(idx, dtype=np.int64)
        joint = idx[:, 0] * len(ACTIONS_MM) + idx[:, 1]
        reward = np.asarray(rewards, dtype=float).sum(axis=1)
        self.core.store(self._check_delta(delta_mm), joint, reward,
                        self._check_delta(next_delta_mm), np.asarray(terminated),
                        self._active(active))
