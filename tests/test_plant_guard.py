"""The Plant interface: guard against bad commands, registry, determinism on CC."""

import numpy as np
import pytest

from madqn.plant import Observation, make_plant
from madqn.robot.cc import CCPlant


def test_unknown_plant_lists_valid_names():
    with pytest.raises(ValueError, match="cc, mujoco, nitinol, remote, twin"):
        make_plant("banana")


def test_reset_and_step_shapes():
    p = make_plant("cc")
    obs = p.reset(seed=0)
    assert isinstance(obs, Observation)
    assert obs.tip_mm.shape == (3,) and obs.q_mm.shape == (2,) and obs.t_s == 0.0
    obs = p.step([0.1, -0.2])
    assert np.allclose(obs.q_mm, [0.1, -0.2]) and obs.t_s == pytest.approx(0.05)
    assert obs.contact_N == 0.0 and not obs.clamped and not obs.refused


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [-np.inf, np.nan]])
def test_non_finite_command_is_refused_and_state_unchanged(bad):
    p = CCPlant()
    p.reset(seed=0)
    before = p.step([0.2, 0.1])
    obs = p.step(bad)
    assert obs.refused and np.array_equal(obs.q_mm, before.q_mm)
    assert np.all(np.isfinite(obs.tip_mm))


def test_huge_command_is_clamped_to_ninety_degrees():
    p = CCPlant()
    p.reset(seed=0)
    obs = p.step([1e12, 1e12])
    assert obs.clamped
    assert np.hypot(*obs.q_mm) == pytest.approx(p.q_limit_mm)
    assert np.all(np.isfinite(obs.tip_mm))
    theta = np.hypot(*obs.q_mm) / p.r_mm
    assert np.rad2deg(theta) == pytest.approx(90.0)


def test_wrong_shape_raises():
    p = CCPlant()
    p.reset()
    with pytest.raises(ValueError, match="shape"):
        p.step([0.1, 0.1, 0.1])


def test_home_straightens_and_keeps_clock():
    p = CCPlant()
    p.reset(seed=0)
    for _ in range(5):
        p.step([0.2, 0.0])
    obs = p.home()
    assert np.allclose(obs.q_mm, 0) and obs.t_s == pytest.approx(0.3)


def test_same_seed_same_observations():
    def roll(seed):
        p = make_plant("cc")
        out = [p.reset(seed=seed).tip_mm]
        rng = np.random.default_rng(5)
        out += [p.step(rng.uniform(-0.2, 0.2, 2)).tip_mm for _ in range(50)]
        return np.array(out)

    assert np.array_equal(roll(3), roll(3))
