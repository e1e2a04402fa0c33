"""The tracking task: actions, per-agent reward (Eqs. 1-2), termination, targets and paths.

Conventions: ``delta_mm = target - tip`` in x and y, shape ``(..., 2)``; agent 0 is the
pitch pair (x), agent 1 the yaw pair (y). Paths are arrays of targets ``(T, 2)`` in mm,
one row per control step at ``dt_s`` (20 Hz by default).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from madqn.kernels import libm
from madqn.plant import DT_S

ACTIONS_MM = np.array([-0.2, -0.1, 0.1, 0.2])  # per agent per step (paper, Section II-B)
MAX_STEPS = 200  # steps per episode (Table 1 / Section III)
ARRIVAL_MM = 0.25  # Euclidean error counted as arrival
HOLD_STEPS = 10  # steps under ARRIVAL_MM that end an episode
HOLD = -1  # action index of an axis that stays still (the single agent's idle axis)
# "counted": HOLD_STEPS steps under the threshold within the episode (the default, see
# docs/readings.md); "consecutive": HOLD_STEPS in a row; "single": the first step under it
# (Section II-C)
TERMINATIONS = ("counted", "consecutive", "single")
AXIS_ACTIONS = "axis"  # single agent: one of the four actions on one axis, the other still
JOINT_ACTIONS = "joint"  # single agent: every (pitch, yaw) pair of actions
# single agent: two 4-output heads (pitch, yaw) in one network, both axes move every step
HEADS_ACTIONS = "heads"
SINGLE_ACTION_SETS = (AXIS_ACTIONS, JOINT_ACTIONS, HEADS_ACTIONS)


def action_mm(index: np.ndarray, actions_mm: np.ndarray = ACTIONS_MM) -> np.ndarray:
    """Cable increments (mm) of per-agent action indices; ``HOLD`` (-1) is 0 mm."""
    idx = np.asarray(index)
    a = np.asarray(actions_mm, dtype=float)
    return np.where(idx == HOLD, 0.0, a[np.where(idx == HOLD, 0, idx)])


def axis_actions(n_actions: int = len(ACTIONS_MM)) -> np.ndarray:
    """The single agent's default action set: per-agent index pairs, shape ``(2 n, 2)``.

    Index ``k`` moves axis ``k // n`` by action ``k % n`` and holds the other axis
    (``HOLD``): "the output of the MADQN neural network can then be halved compared to
    the single agent NN" (Section II-D), so the single agent has twice MADQN's 4 outputs.
    """
    k = np.arange(2 * n_actions)
    out = np.full((2 * n_actions, 2), HOLD)
    out[k, k // n_actions] = k % n_actions
    return out


def joint_index_pairs(n_actions: int = len(ACTIONS_MM)) -> np.ndarray:
    """All per-agent index pairs ``(n^2, 2)``: index ``k`` is ``(k // n, k % n)``."""
    k = np.arange(n_actions * n_actions)
    return np.stack([k // n_actions, k % n_actions], axis=1)


def single_action_pairs(actions: str = AXIS_ACTIONS) -> np.ndarray:
    """Per-agent index pairs of a single-agent action set (``"axis"``: 8, ``"joint"``: 16).

    ``"heads"`` executes the same 16 pairs as ``"joint"`` (index ``k = 4 p + y``), chosen
    by two 4-output heads of one 8-output network rather than one output per pair
    (:class:`madqn.agents.dqn.HeadsDQN`).
    """
    if actions == AXIS_ACTIONS:
        return axis_actions()
    if actions in (JOINT_ACTIONS, HEADS_ACTIONS):
        return joint_index_pairs()
    raise ValueError(f"single-agent actions must be one of {SINGLE_ACTION_SETS}, "
                     f"got {actions!r}")


def joint_actions(actions_mm: np.ndarray = ACTIONS_MM) -> np.ndarray:
    """The single-agent action set: all (pitch, yaw) pairs, shape ``(16, 2)``.

    Index ``k`` is the pair ``(k // 4, k % 4)`` of per-agent indices.
    """
    a = np.asarray(actions_mm, dtype=float)
    return np.stack(np.meshgrid(a, a, indexing="ij"), axis=-1).reshape(-1, 2)


def agent_rewards(delta_prev_mm: np.ndarray, delta_mm: np.ndarray) -> np.ndarray:
    """Per-agent reward ``r = -|delta| + mu`` on each agent's own axis, shape ``(..., 2)``.

    ``mu`` is +1 when the agent's error magnitude shrank, -1 when it grew and 0 when it is
    unchanged. The paper writes the signed difference; the magnitude is what its text
    means ("moving towards the target") and is the reading used here (assumption).
    """
    d0 = np.abs(np.asarray(delta_prev_mm, dtype=float))
    d1 = np.abs(np.asarray(delta_mm, dtype=float))
    return -d1 + np.sign(d0 - d1)


@dataclass(frozen=True)
class TaskConfig:
    """The task's readings: ``termination`` is ``"counted"`` (10 steps under 0.25 mm within
    the episode, the default), ``"consecutive"`` (10 in a row) or ``"single"`` (the first
    step under 0.25 mm), see :class:`Termination`."""

    termination: str = "counted"

    def __post_init__(self) -> None:
        if self.termination not in TERMINATIONS:
            raise ValueError(f"termination must be one of {TERMINATIONS}, "
                             f"got {self.termination!r}")


class Termination:
    """Episode end for ``n`` parallel episodes: arrival held, or the step limit.

    ``update(error_mm)`` is called once per step with the Euclidean errors ``(n,)`` and
    returns ``(terminated, truncated)`` boolean arrays. ``terminated`` (a true end: no
    bootstrap) means the error was under ``threshold_mm`` on ``hold_steps`` steps of the
    episode (``mode="counted"``, the default), on ``hold_steps`` steps in a row
    (``mode="consecutive"``) or on one step (``mode="single"``, ``hold_steps`` unused);
    ``truncated`` is the ``max_steps`` time limit. Section III: "when the state error is
    less than 0.25 mm for 10 iteration steps"; in a row is unreachable on the CC plant at
    the training target (docs/readings.md). Section II-C: "When the Eucledian [sic] distance
    between the robot tip and the target position is less than 0.25 mm, the robot tip is
    considered to have arrived at the target position and the episode is terminated".
    """

    def __init__(self, n: int = 1, max_steps: int = MAX_STEPS, threshold_mm: float = ARRIVAL_MM,
                 hold_steps: int = HOLD_STEPS, mode: str = "counted"):
        if max_steps < 1 or hold_steps < 1 or threshold_mm <= 0:
            raise ValueError("max_steps and hold_steps must be >= 1 and threshold_mm > 0")
        if mode not in TERMINATIONS:
            raise ValueError(f"termination must be one of {TERMINATIONS}, got {mode!r}")
        self.n, self.max_steps, self.mode = n, max_steps, mode
        self.threshold_mm, self.hold_steps = threshold_mm, hold_steps
        self.reset()

    def reset(self, mask: np.ndarray | None = None) -> None:
        if mask is None:
            self.steps = np.zeros(self.n, dtype=int)
            self.held = np.zeros(self.n, dtype=int)
        else:
            self.steps[mask] = 0
            self.held[mask] = 0

    def update(self, error_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        err = np.asarray(error_mm, dtype=float).reshape(self.n)
        self.steps += 1
        under = err < self.threshold_mm
        reset_to = self.held if self.mode == "counted" else 0
        self.held = np.where(under, self.held + 1, reset_to)
        terminated = self.held >= (1 if self.mode == "single" else self.hold_steps)
        truncated = (self.steps >= self.max_steps) & ~terminated
        return terminated, truncated


# -- paths -----------------------------------------------------------------------------
def _n_steps(duration_s: float, dt_s: float) -> int:
    if not (duration_s > 0 and dt_s > 0):
        raise ValueError("duration_s and dt_s must be positive")
    return int(round(duration_s / dt_s))


def point(target_mm, duration_s: float = MAX_STEPS * DT_S, dt_s: float = DT_S) -> np.ndarray:
    """A fixed target held for ``duration_s``."""
    target = np.asarray(target_mm, dtype=float).reshape(1, 2)
    return np.tile(target, (_n_steps(duration_s, dt_s), 1))


def circle(center_mm=(8.0, 8.0), radius_mm: float = 5.0, period_s: float = 40.0,
           loops: float = 1.0, dt_s: float = DT_S) -> np.ndarray:
    """Counter-clockwise circle starting at angle 0 (the point right of the centre)."""
    t = np.arange(_n_steps(period_s * loops, dt_s)) * dt_s
    ang = 2 * np.pi * t / period_s
    c = np.asarray(center_mm, dtype=float)
    return c + radius_mm * np.stack([libm.cos(ang), libm.sin(ang)], axis=-1)


def square(center_mm=(8.0, 8.0), side_mm: float = 8.0, period_s: float = 40.0,
           loops: float = 1.0, dt_s: float = DT_S) -> np.ndarray:
    """Square traversed at constant speed, starting at a corner."""
    t = np.arange(_n_steps(period_s * loops, dt_s)) * dt_s
    u = (t / period_s % 1.0) * 4.0  # 0..4 along the perimeter, one unit per side
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float) * side_mm / 2
    k = np.minimum(u.astype(int), 3)
    f = (u - k)[:, None]
    return np.asarray(center_mm, dtype=float) + corners[k] * (1 - f) + corners[k + 1] * f


def infinity(center_mm=(8.0, 8.0), width_mm: float = 10.0, height_mm: float = 5.0,
             period_s: float = 40.0, loops: float = 1.0, dt_s: float = DT_S) -> np.ndarray:
    """Lemniscate of Gerono: ``x = w/2 sin(s)``, ``y = h/2 sin(2 s)``."""
    t = np.arange(_n_steps(period_s * loops, dt_s)) * dt_s
    s = 2 * np.pi * t / period_s
    xy = np.stack([width_mm / 2 * libm.sin(s), height_mm / 2 * libm.sin(2 * s)], axis=-1)
    return np.asarray(center_mm, dtype=float) + xy


def line(start_mm=(-15.0, 10.0), end_mm=(15.0, 10.0), duration_s: float = 30.0,
         dt_s: float = DT_S) -> np.ndarray:
    """Straight segment from ``start_mm`` to ``end_mm`` at constant speed."""
    n = _n_steps(duration_s, dt_s)
    f = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(start_mm, float) * (1 - f) + np.asarray(end_mm, float) * f


TRAJECTORIES = {"point": point, "circle": circle, "square": square, "infinity": infinity,
                "line": line}


def make_trajectory(name: str, **params) -> np.ndarray:
    """Path ``(T, 2)`` in mm by name; ``ValueError`` lists the valid names."""
    if name not in TRAJECTORIES:
        raise ValueError(f"unknown trajectory {name!r}; valid names: {', '.join(TRAJECTORIES)}")
    from madqn.validate import check_path_mm

    return check_path_mm(f"trajectory {name!r}", TRAJECTORIES[name](**params))
