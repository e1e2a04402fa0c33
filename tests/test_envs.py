"""The continuum_tracking_v0 environments: API conformance, task semantics, bad input."""

from __future__ import annotations

import importlib.util
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import madqn  # noqa: F401  (registers the gymnasium env)
from madqn.envs import ENV_ID, continuum_tracking_v0
from madqn.shield import ShieldConfig
from madqn.task import ACTIONS_MM, agent_rewards, make_trajectory

INFO_KEYS = {"tip_mm", "target_mm", "q_mm", "action_mm", "boundary_mm", "contact_N", "error_mm"}


def _strict_check_env(env):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning is a failure
        check_env(env)


@pytest.mark.parametrize("kwargs", [{}, {"shield": True, "target_mm": (0.0, 8.0)},
                                    {"trajectory": "circle", "max_steps": 50}])
def test_gymnasium_env_passes_checker(kwargs):
    env = gymnasium.make(ENV_ID, **kwargs)
    assert env.action_space.n == 8  # the 8 axis actions (docs/readings.md item 2)
    assert env.observation_space.shape == (2,) and env.observation_space.dtype == np.float32
    _strict_check_env(env.unwrapped)


@pytest.mark.parametrize("kwargs", [{}, {"shield": {"K_mm": 3.0, "distance": "own_axis"}}])
def test_parallel_env_passes_api_test(kwargs):
    env = continuum_tracking_v0.parallel_env(**kwargs)
    assert env.possible_agents == ["pitch", "yaw"]
    for agent in env.possible_agents:
        assert env.action_space(agent).n == 4 and env.observation_space(agent).shape == (2,)
    parallel_api_test(env, num_cycles=300)


def test_observation_reward_and_info_follow_the_task():
    env = continuum_tracking_v0.parallel_env(target_mm=(5.0, 3.0))
    obs, infos = env.reset(seed=1)
    assert np.allclose(obs["pitch"], [5.0, 3.0]) and INFO_KEYS <= set(infos["yaw"])
    rng = np.random.default_rng(0)
    prev = obs["pitch"].astype(float)
    for _ in range(20):
        act = {"pitch": int(rng.integers(4)), "yaw": int(rng.integers(4))}
        obs, rew, _, _, infos = env.step(act)
        info = infos["pitch"]
        delta = info["target_mm"] - info["tip_mm"][:2]
        assert np.allclose(obs["pitch"], delta, atol=1e-5) and np.array_equal(obs["yaw"],
                                                                               obs["pitch"])
        assert np.array_equal(info["action_mm"], ACTIONS_MM[[act["pitch"], act["yaw"]]])
        expected = agent_rewards(prev, delta)
        assert [rew["pitch"], rew["yaw"]] == pytest.approx(expected.tolist(), abs=1e-4)
        assert info["error_mm"] == pytest.approx(np.hypot(*delta))
        prev = delta


def test_single_agent_reward_is_the_sum_and_actions_are_joint():
    genv = gymnasium.make(ENV_ID, actions="joint").unwrapped
    assert genv.action_space.n == 16
    penv = continuum_tracking_v0.parallel_env()
    genv.reset(seed=3)
    penv.reset(seed=3)
    for k in (0, 5, 15, 6, 9):
        obs, reward, *_, info = genv.step(k)
        pobs, prew, *_ = penv.step({"pitch": k // 4, "yaw": k % 4})
        assert np.array_equal(obs, pobs["pitch"])
        assert reward == pytest.approx(prew["pitch"] + prew["yaw"])
        assert np.array_equal(info["action_mm"], ACTIONS_MM[[k // 4, k % 4]])


def test_single_agent_has_eight_axis_actions_by_default():
    env = gymnasium.make(ENV_ID).unwrapped
    assert env.action_space.n == 8
    env.reset(seed=3)
    for k in range(8):
        *_, info = env.step(k)
        moved = info["action_mm"]
        assert moved[1 - k // 4] == 0.0 and moved[k // 4] == ACTIONS_MM[k % 4]


def test_same_seed_same_episode():
    def rollout(seed):
        env = gymnasium.make(ENV_ID, shield=True)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(50):
            obs, reward, *_ = env.step(env.action_space.sample())
            out += [obs, np.float32(reward)]
        return np.concatenate([np.ravel(x) for x in out])

    assert np.array_equal(rollout(4), rollout(4))
    assert not np.array_equal(rollout(4), rollout(5))  # the seeded action stream differs


def test_shield_shrinks_actions_near_the_target():
    env = continuum_tracking_v0.parallel_env(target_mm=(0.3, -0.2), shield=ShieldConfig())
    _, infos = env.reset(seed=0)
    assert np.all(infos["pitch"]["boundary_mm"] < 0.2)
    _, _, _, _, infos = env.step({"pitch": 3, "yaw": 0})
    assert np.all(np.abs(infos["pitch"]["action_mm"]) <= infos["pitch"]["boundary_mm"] + 1e-12)
    assert np.all(np.abs(infos["pitch"]["action_mm"]) < 0.2)


def test_arrival_terminates_and_step_limit_truncates():
    env = continuum_tracking_v0.parallel_env(target_mm=(6.0, -4.0), shield=True)
    obs, infos = env.reset(seed=0)
    done, steps = False, 0
    while not done:  # greedy on each axis: full steps far away, the small ones near
        delta, near = obs["pitch"], infos["pitch"]["error_mm"] < 1.0
        idx = np.where(delta > 0, 2, 1) if near else np.where(delta > 0, 3, 0)
        obs, _, term, trunc, infos = env.step({"pitch": int(idx[0]), "yaw": int(idx[1])})
        steps += 1
        done = term["pitch"] or trunc["pitch"]
    assert term["pitch"] and term["yaw"] and not trunc["pitch"] and steps < 100
    assert env.agents == []
    env = gymnasium.make(ENV_ID, target_mm=(15.0, 0.0)).unwrapped
    env.reset(seed=0)
    for k in range(1, 201):
        _, _, term, trunc, _ = env.step(0)  # pulls away from the target: never arrives
        assert not term and trunc == (k == 200)


@pytest.mark.parametrize("trajectory", ["circle", {"name": "line", "duration_s": 2.0},
                                        make_trajectory("square")[:30]])
def test_trajectory_target_advances_each_step(trajectory):
    env = gymnasium.make(ENV_ID, trajectory=trajectory, max_steps=25).unwrapped
    path = env.core.path_mm
    _, info = env.reset(seed=0)
    targets = [info["target_mm"]]
    for _ in range(25):
        *_, trunc, info = env.step(5)
        targets.append(info["target_mm"])
    assert trunc
    expected = path[np.minimum(np.arange(26), len(path) - 1)]
    assert np.array_equal(np.array(targets), expected)


def test_sb3_dqn_trains_briefly():
    sb3 = pytest.importorskip("stable_baselines3")
    env = gymnasium.make(ENV_ID, shield=True)
    model = sb3.DQN("MlpPolicy", env, learning_starts=100, buffer_size=500, batch_size=32,
                    train_freq=10, target_update_interval=50, seed=0, verbose=0, device="cpu")
    model.learn(total_timesteps=300)
    assert model.num_timesteps == 300 and model._n_updates > 0
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(int(action))


@pytest.mark.parametrize("kwargs, message", [
    ({"plant": "rigid"}, "valid names: cc, twin, mujoco, nitinol"),
    ({"scene": "water"}, "valid names: free, foam, rod"),
    ({"payload_g": 10.0}, "CC model has no loads"),
    ({"scene": "foam"}, "CC model has no loads"),
    ({"target_mm": (1.0, 2.0), "trajectory": "circle"}, "not both"),
    ({"trajectory": "spiral"}, "valid names"),
    ({"trajectory": np.zeros((4, 3))}, "shape"),
    ({"shield": {"k": 2.0}}, "valid fields"),
    ({"target_mm": (np.nan, 0.0)}, "finite"),
])
def test_bad_kwargs_raise_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        continuum_tracking_v0.parallel_env(**kwargs)
    with pytest.raises(ValueError, match=message):
        gymnasium.make(ENV_ID, **kwargs)


def _module_missing(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is None
    except ModuleNotFoundError:
        return True


@pytest.mark.skipif(_module_missing("madqn.robot.twin"),
                    reason="the hardware twin (madqn.robot.twin.TwinPlant) is not available yet")
@pytest.mark.parametrize("scene", ["free", "foam", "rod"])
def test_twin_plant_with_loads(scene):
    env = gymnasium.make(ENV_ID, plant="twin", payload_g=10.0, scene=scene).unwrapped
    _strict_check_env(env)
    _, info = env.reset(seed=0)
    *_, info = env.step(6)
    assert INFO_KEYS <= set(info) and np.isfinite(info["contact_N"])


@pytest.mark.skipif(_module_missing("madqn.robot.notched"),
                    reason="the nitinol robot (madqn.robot.notched) is not available yet")
def test_nitinol_plant_with_payload():
    env = continuum_tracking_v0.parallel_env(plant="nitinol", payload_g=10.0)
    parallel_api_test(env, num_cycles=50)


def test_mujoco_plant_passes_both_checkers_with_the_hung_payload():
    env = gymnasium.make(ENV_ID, plant="mujoco", payload_g=30.0, max_steps=20).unwrapped
    _strict_check_env(env)
    _, info = env.reset(seed=0)
    *_, info = env.step(6)
    assert INFO_KEYS <= set(info) and np.isfinite(info["tip_mm"]).all()
    parallel_api_test(continuum_tracking_v0.parallel_env(plant="mujoco", max_steps=20),
                      num_cycles=30)
