"""One control step, shared by the control loop (:mod:`madqn.run`) and the envs.

Per active seed: the controller's output (per-agent action indices for a discrete
controller, cable increments in mm otherwise) goes through the shield (Algorithm 2; a
continuous controller is unshielded), the plant steps, and the per-agent rewards (Eqs.
1-2) and the error are measured against the target the action was chosen for. The
delta the next action sees is the caller's: its target may move on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from madqn.kernels import libm
from madqn.plant import Observation, Plant
from madqn.shield import ShieldConfig, safe_actions
from madqn.task import action_mm, agent_rewards


@dataclass
class StepOutcome:
    """What one step did, per seed: every array is ``(S, 2)`` except ``error_mm`` ``(S,)``."""

    chosen_mm: np.ndarray  # the controller's increments before the shield, mm
    action_mm: np.ndarray  # the increments sent to the plant, mm
    boundary_mm: np.ndarray  # the shield's boundary (NaN or the step cap if none), mm
    next_delta_mm: np.ndarray  # target - measured tip after the step, same target, mm
    error_mm: np.ndarray  # |next_delta_mm|, mm
    rewards: np.ndarray  # per-agent rewards (pitch, yaw)


def measured_tips(obs: Sequence[Observation]) -> np.ndarray:
    """Measured tip (x, y) of each observation, mm, shape ``(S, 2)``."""
    return np.stack([o.tip_mm[:2] for o in obs])


def control_step(plants: Sequence[Plant], obs: list[Observation], target_mm: np.ndarray,
                 delta_mm: np.ndarray, out: np.ndarray, discrete: bool,
                 shield: ShieldConfig | Sequence[ShieldConfig], active: np.ndarray,
                 dq_max_mm: float = np.nan) -> StepOutcome:
    """Shield ``out`` (S, 2), step the active plants and score the step.

    ``obs`` is updated in place for the active seeds; ``target_mm`` and ``delta_mm``
    ``(S, 2)`` are the target and the error the action was chosen for. ``shield``: one
    config for every seed, or one per seed slot (stacked conditions).
    """
    if discrete:
        chosen = action_mm(out)
        action, boundary = _shield(out, delta_mm, shield)
    else:
        chosen = action = np.asarray(out, dtype=float)
        boundary = np.full_like(action, dq_max_mm)
    for s in np.flatnonzero(active):
        obs[s] = plants[s].step(action[s])
    next_delta = target_mm - measured_tips(obs)
    return StepOutcome(chosen, action, boundary, next_delta,
                       libm.hypot(next_delta[:, 0], next_delta[:, 1]),
                       agent_rewards(delta_mm, next_delta))


def _shield(index: np.ndarray, delta_mm: np.ndarray,
            shield: ShieldConfig | Sequence[ShieldConfig]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`madqn.shield.safe_actions` with one config, or one per slot (grouped)."""
    if isinstance(shield, ShieldConfig):
        return safe_actions(index, delta_mm, shield)
    if len(shield) != len(index):
        raise ValueError(f"{len(shield)} shield configs for {len(index)} seed slots")
    action, boundary = np.empty(index.shape), np.empty(index.shape)
    for cfg in dict.fromkeys(shield):
        rows = np.array([c == cfg for c in shield])
        action[rows], boundary[rows] = safe_actions(index[rows], delta_mm[rows], cfg)
    return action, boundary
