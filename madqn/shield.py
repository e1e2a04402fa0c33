"""The shield of Algorithm 2: shrink each agent's action set near the target.

For each agent, if the distance ``|delta| > K`` the original set ``A`` is kept; otherwise
the set is rescaled so that its boundary is ``max(beta |delta|, floor)`` (never more than
the original boundary), and the chosen action's index picks the safe action.

Two readings the paper leaves open are options (defaults are assumptions, see README):

* ``distance``: ``"euclidean"`` (the text: "adaptive to the Euclidean distance") or
  ``"own_axis"`` (each agent's own ``|delta_i|``, as Algorithm 2 could be read);
* ``safe_set``: ``"scaled"`` (``A * boundary / max|A|``, which equals ``A`` at ``|delta| = K``
  for the paper's K and beta) or ``"uniform"`` (four points evenly spread on
  ``[-boundary, boundary]``, the literal line 2 of Algorithm 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from madqn.kernels import libm
from madqn.task import ACTIONS_MM, HOLD

DISTANCES = ("euclidean", "own_axis")
SAFE_SETS = ("scaled", "uniform")


@dataclass(frozen=True)
class ShieldConfig:
    """Shield parameters; the paper's values are the defaults (Section II-C)."""

    enabled: bool = True
    K_mm: float = 2.0
    beta: float = 0.1
    min_boundary_mm: float = 0.05
    distance: str = "euclidean"
    safe_set: str = "scaled"

    def __post_init__(self):
        if self.distance not in DISTANCES:
            raise ValueError(f"shield distance must be one of {DISTANCES}, got {self.distance!r}")
        if self.safe_set not in SAFE_SETS:
            raise ValueError(f"shield safe_set must be one of {SAFE_SETS}, got {self.safe_set!r}")
        if not (self.K_mm >= 0 and self.beta >= 0 and self.min_boundary_mm > 0):
            raise ValueError("shield needs K_mm >= 0, beta >= 0 and min_boundary_mm > 0")


OFF = ShieldConfig(enabled=False)


def boundary_mm(delta_mm: np.ndarray, cfg: ShieldConfig,
                actions_mm: np.ndarray = ACTIONS_MM) -> np.ndarray:
    """Boundary of each agent's safe set, shape ``(..., 2)`` for ``delta_mm`` (..., 2)."""
    d = np.asarray(delta_mm, dtype=float)
    a_max = float(np.max(np.abs(actions_mm)))
    if cfg.distance == "euclidean":
        dist = np.repeat(libm.hypot(d[..., 0], d[..., 1])[..., None], d.shape[-1], axis=-1)
    else:
        dist = np.abs(d)
    if not cfg.enabled:
        return np.full(d.shape, a_max)
    shrunk = np.clip(cfg.beta * dist, cfg.min_boundary_mm, a_max)
    return np.where(dist > cfg.K_mm, a_max, shrunk)


def safe_actions(index: np.ndarray, delta_mm: np.ndarray, cfg: ShieldConfig,
                 actions_mm: np.ndarray = ACTIONS_MM) -> tuple[np.ndarray, np.ndarray]:
    """Map chosen action indices ``(..., 2)`` to executed cable increments.

    Returns ``(action_mm, boundary_mm)``, both ``(..., 2)``. With the shield off, or beyond
    ``K``, ``action_mm`` is exactly ``actions_mm[index]``; an axis that holds
    (``madqn.task.HOLD``) does not move.
    """
    a = np.asarray(actions_mm, dtype=float)
    hold = np.asarray(index) == HOLD
    idx = np.where(hold, 0, np.asarray(index))
    b = boundary_mm(delta_mm, cfg, a)
    a_max = float(np.max(np.abs(a)))
    if cfg.safe_set == "scaled":
        unit = a / a_max
    else:
        unit = np.linspace(-1.0, 1.0, a.size)
    shielded = unit[idx] * b
    full = b >= a_max  # unshielded: the original set, bit for bit
    return np.where(hold, 0.0, np.where(full, a[idx], shielded)), b
