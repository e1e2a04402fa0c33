"""Tip tracking on a continuum manipulator, as a PettingZoo parallel env and a Gymnasium env.

Both wrap one plant (``"cc"``, ``"twin"`` or ``"nitinol"``) and one target path:

* :func:`parallel_env`: agents ``"pitch"`` and ``"yaw"``; each observes
  ``delta = target - tip`` (x, y) in mm as ``Box(2,) float32``, acts in ``Discrete(4)``
  over :data:`madqn.task.ACTIONS_MM` on its own cable pair and is rewarded on its own
  axis (:func:`madqn.task.agent_rewards`).
* :class:`ContinuumTrackingEnv` (``"madqn/ContinuumTracking-v0"``): one agent and the
  summed reward, with ``Discrete(8)`` by default (``actions="axis"``: action ``k`` moves
  axis ``k // 4`` by ``ACTIONS_MM[k % 4]``, the other axis still; the paper's MADQN output
  is "halved compared to the single agent NN") or ``Discrete(16)`` with
  ``actions="joint"`` (index ``k`` is the pair ``(k // 4, k % 4)``).

The chosen actions pass through the shield (Algorithm 2) before the plant; ``info`` holds
what was executed. An episode starts straight (seeded reset, or the robot returns home)
and ends per :class:`madqn.task.Termination`.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from madqn.plant import Plant, make_plant, plant_class, plant_parameters
from madqn.robot import cc
from madqn.shield import OFF, ShieldConfig, boundary_mm
from madqn.step import control_step
from madqn.task import (
    ACTIONS_MM,
    ARRIVAL_MM,
    AXIS_ACTIONS,
    HOLD_STEPS,
    MAX_STEPS,
    Termination,
    make_trajectory,
    single_action_pairs,
)
from madqn.validate import check_number, check_path_mm, check_point_mm, model_reach_mm

ENV_PLANTS = ("cc", "twin", "mujoco", "nitinol")
SCENES = ("free", "foam", "rod")
AGENTS = ("pitch", "yaw")
DEFAULT_TARGET_MM = (10.0, -10.0)  # sim_train target (paper, Section III-A)


def _shield_config(shield: ShieldConfig | Mapping[str, Any] | bool | None) -> ShieldConfig:
    if isinstance(shield, ShieldConfig):
        return shield
    if shield is None or shield is False:
        return OFF
    if shield is True:
        return ShieldConfig()
    if isinstance(shield, Mapping):
        try:
            return ShieldConfig(**shield)
        except TypeError as exc:
            fields = ", ".join(inspect.signature(ShieldConfig).parameters)
            raise ValueError(f"bad shield fields {dict(shield)}; valid fields: {fields}") from exc
    raise ValueError(f"shield must be a ShieldConfig, a dict of its fields or a bool, "
                     f"got {type(shield).__name__}")


def _path(target_mm, trajectory, trajectory_params: Mapping[str, Any] | None) -> np.ndarray:
    """Targets ``(T, 2)`` in mm from a point, a named trajectory or an array."""
    if trajectory is None:
        return check_point_mm("target_mm", DEFAULT_TARGET_MM if target_mm is None
                              else target_mm)[None, :]
    if target_mm is not None:
        raise ValueError("give either target_mm or trajectory, not both")
    if isinstance(trajectory, str):
        return make_trajectory(trajectory, **dict(trajectory_params or {}))
    if isinstance(trajectory, Mapping):
        params = dict(trajectory)
        if "name" not in params:
            raise ValueError("a trajectory dict needs a 'name' key (and the path's parameters)")
        return make_trajectory(params.pop("name"), **params)
    return check_path_mm("trajectory", trajectory)


def _env_plant(plant: str, payload_g: float, scene: str,
               plant_params: Mapping[str, Any] | None) -> Plant:
    """``make_plant`` with the env's checks: ``payload_g`` and ``scene`` go only to
    models that take them."""
    if plant not in ENV_PLANTS:
        raise ValueError(f"unknown plant {plant!r}; valid names: {', '.join(ENV_PLANTS)}")
    if scene not in SCENES:
        raise ValueError(f"unknown scene {scene!r}; valid names: {', '.join(SCENES)}")
    check_number("payload_g", payload_g, 0.0)
    accepted = plant_parameters(plant_class(plant))
    params = dict(plant_params or {})
    for key, value, neutral in (("payload_g", float(payload_g), 0.0), ("scene", scene, "free")):
        if key in params:
            raise ValueError(f"pass {key} as its own argument, not in plant_params")
        if key in accepted:
            params[key] = value
        elif value != neutral:
            label = "CC" if plant == "cc" else plant
            raise ValueError(f"the {label} model has no loads: {plant!r} takes no {key} "
                             f"(payload_g must be 0 and scene 'free'), got {key}={value!r}")
    return make_plant(plant, **params)


class TrackingCore:
    """The task shared by both envs: plant, path, shield, rewards and termination.

    ``max_steps`` ends an episode (truncation); ``hold_steps`` consecutive steps within
    ``threshold_mm`` end it as arrival (termination). For a moving path ``hold_steps``
    defaults to "never" so the whole path is tracked; the target advances one sample per
    step and holds the last one.
    """

    def __init__(self, plant: str = "cc", payload_g: float = 0.0, scene: str = "free",
                 target_mm=None, trajectory=None,
                 trajectory_params: Mapping[str, Any] | None = None,
                 shield: ShieldConfig | Mapping[str, Any] | bool | None = False,
                 plant_params: Mapping[str, Any] | None = None, max_steps: int = MAX_STEPS,
                 hold_steps: int | None = None, threshold_mm: float = ARRIVAL_MM):
        self.path_mm = _path(target_mm, trajectory, trajectory_params)
        self.shield = _shield_config(shield)
        check_path_mm("target_mm" if trajectory is None else "trajectory", self.path_mm,
                      model_reach_mm(plant, plant_params))
        self.plant = _env_plant(plant, payload_g, scene, plant_params)
        if hold_steps is None:
            hold_steps = HOLD_STEPS if trajectory is None else max_steps + 1
        self.termination = Termination(1, max_steps, threshold_mm, hold_steps)
        self.max_steps = int(max_steps)
        self._seeded = False

    def target(self, k: int) -> np.ndarray:
        return self.path_mm[min(k, len(self.path_mm) - 1)]

    def reset(self, seed: int | None) -> tuple[np.ndarray, dict]:
        """Straighten the robot; a seed (or the first reset) restarts the plant."""
        if seed is not None or not self._seeded:
            obs = self.plant.reset(seed)
            self._seeded = True
        else:
            obs = self.plant.home()
        self.termination.reset()
        self.k, self._obs = 0, obs
        self.delta_mm = self.target(0) - obs.tip_mm[:2]
        return self.delta_mm.astype(np.float32), self._info(
            obs, np.zeros(2), boundary_mm(self.delta_mm, self.shield))

    def step(self, index: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool, bool, dict]:
        """Apply per-agent action indices ``(2,)``; rewards are per agent, shape ``(2,)``.

        The step is :func:`madqn.step.control_step`, as in the pipeline's control loop:
        rewards, termination and ``info["step_error_mm"]`` are measured against the target
        the action was chosen for; the returned observation (and ``info["error_mm"]``) is
        the delta to the next target.
        """
        obs = [self._obs]
        st = control_step([self.plant], obs, self.target(self.k)[None], self.delta_mm[None],
                          np.asarray(index)[None], True, self.shield, np.ones(1, bool))
        self._obs = obs[0]
        terminated, truncated = self.termination.update(st.error_mm)
        self.k += 1
        self.delta_mm = self.target(self.k) - self._obs.tip_mm[:2]
        info = self._info(self._obs, st.action_mm[0], st.boundary_mm[0])
        info["step_error_mm"] = float(st.error_mm[0])
        return self.delta_mm.astype(np.float32), st.rewards[0], bool(terminated[0]), \
            bool(truncated[0]), info

    def _info(self, obs, action_mm: np.ndarray, bound_mm: np.ndarray) -> dict:
        """``target_mm`` and ``error_mm`` belong to the returned observation (the next
        target); ``step_error_mm``, after a step, to the target the step was scored on."""
        return {"tip_mm": obs.tip_mm.copy(), "target_mm": self.target(self.k).copy(),
                "q_mm": obs.q_mm.copy(), "action_mm": np.asarray(action_mm, float).copy(),
                "boundary_mm": np.asarray(bound_mm, float).copy(),
                "contact_N": float(obs.contact_N), "error_mm": float(np.hypot(*self.delta_mm)),
                "true_tip_mm": obs.true_tip_mm.copy(), "payload_g": float(obs.payload_g),
                "t_s": float(obs.t_s), "step": self.k, "clamped": obs.clamped}

    def close(self) -> None:
        self.plant.close()


def _observation_space(path_mm: np.ndarray) -> spaces.Box:
    """``delta`` bounds: the tip stays within a segment length of the axis; twice that
    leaves room for tracker noise and longer builds."""
    limit = float(np.max(np.abs(path_mm))) + 2 * cc.L_MM
    return spaces.Box(-limit, limit, shape=(2,), dtype=np.float32)


class ContinuumTrackingParallelEnv(ParallelEnv):
    """Two agents, ``"pitch"`` (x) and ``"yaw"`` (y); see the module docstring."""

    metadata = {"name": "continuum_tracking_v0", "render_modes": [], "is_parallelizable": True}
    render_mode = None

    def __init__(self, **kwargs):
        self.core = TrackingCore(**kwargs)
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self._obs_space = {a: _observation_space(self.core.path_mm) for a in AGENTS}
        self._act_space = {a: spaces.Discrete(len(ACTIONS_MM)) for a in AGENTS}

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_space[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._act_space[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            for i, a in enumerate(AGENTS):
                self._act_space[a].seed(seed + i)
        delta, info = self.core.reset(seed)
        self.agents = list(AGENTS)
        return {a: delta.copy() for a in AGENTS}, {a: dict(info) for a in AGENTS}

    def step(self, actions: Mapping[str, int]):
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"step() needs an action for every live agent; missing {missing}")
        index = np.array([int(actions[a]) for a in AGENTS])
        delta, rewards, terminated, truncated, info = self.core.step(index)
        agents = list(self.agents)
        if terminated or truncated:
            self.agents = []
        return ({a: delta.copy() for a in agents},
                {a: float(r) for a, r in zip(agents, rewards, strict=True)},
                {a: terminated for a in agents}, {a: truncated for a in agents},
                {a: dict(info) for a in agents})

    def close(self) -> None:
        self.core.close()


class ContinuumTrackingEnv(gymnasium.Env):
    """Single-agent view: ``Discrete(8)`` axis actions (``actions="joint"``: the 16 joint
    actions) and the summed reward."""

    metadata = {"render_modes": []}

    def __init__(self, actions: str = AXIS_ACTIONS, **kwargs):
        self.pairs = single_action_pairs(actions)  # (n, 2) per-agent indices, HOLD = still
        self.core = TrackingCore(**kwargs)
        self.observation_space = _observation_space(self.core.path_mm)
        self.action_space = spaces.Discrete(len(self.pairs))

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.action_space.seed(seed)
        return self.core.reset(seed)

    def step(self, action: int):
        k = int(action)
        if not self.action_space.contains(k):
            raise ValueError(f"action must be in 0..{self.action_space.n - 1}, got {action!r}")
        delta, rewards, terminated, truncated, info = self.core.step(self.pairs[k])
        info["rewards"] = rewards.copy()
        return delta, float(rewards.sum()), terminated, truncated, info

    def close(self) -> None:
        self.core.close()


def parallel_env(**kwargs) -> ContinuumTrackingParallelEnv:
    """The PettingZoo parallel env; keyword arguments as :class:`TrackingCore`."""
    return ContinuumTrackingParallelEnv(**kwargs)
