"""Constant-curvature kinematics: closed forms, Jacobian, arc length, bend direction."""

import numpy as np
import pytest

from madqn.robot import cc


def test_straight_tip_is_on_axis():
    assert np.allclose(cc.tip_mm(np.zeros(2)), [0.0, 0.0, cc.L_MM])


def test_tip_against_closed_form_planar_bend():
    theta = np.pi / 2
    q = np.array([theta * cc.R_MM, 0.0])
    x, y, z = cc.tip_mm(q)
    # a quarter circle of length L has radius 2L/pi
    rad = 2 * cc.L_MM / np.pi
    assert x == pytest.approx(rad) and y == pytest.approx(0.0) and z == pytest.approx(rad)


def test_tip_diagonal_bend_closed_form():
    q = np.array([2.0, 2.0])
    theta = np.hypot(*q) / cc.R_MM
    rho = cc.L_MM * (1 - np.cos(theta)) / theta
    tip = cc.tip_mm(q)
    assert np.hypot(tip[0], tip[1]) == pytest.approx(rho)
    assert tip[0] == pytest.approx(tip[1])
    assert tip[2] == pytest.approx(cc.L_MM * np.sin(theta) / theta)


@pytest.mark.parametrize("q", [[0.0, 0.0], [1e-4, -2e-4], [0.7, -0.3], [3.0, 2.0], [-4.0, 1.5]])
def test_jacobian_matches_finite_differences(q):
    q = np.array(q)
    eps = 1e-6
    fd = np.stack([(cc.tip_mm(q + eps * e)[:2] - cc.tip_mm(q - eps * e)[:2]) / (2 * eps)
                   for e in np.eye(2)], axis=-1)
    assert np.allclose(cc.jacobian(q), fd, atol=1e-6)


def test_jacobian_near_straight_is_smooth_and_nonsingular():
    j0 = cc.jacobian(np.zeros(2))
    assert np.allclose(j0, np.eye(2) * cc.L_MM / 2 / cc.R_MM)
    j_small = cc.jacobian(np.array([cc.R_MM * 0.0099, 0.0]))
    j_big = cc.jacobian(np.array([cc.R_MM * 0.0101, 0.0]))
    assert np.allclose(j_small, j_big, rtol=1e-4)


def test_batched_shapes():
    q = np.random.default_rng(0).uniform(-3, 3, size=(4, 5, 2))
    assert cc.tip_mm(q).shape == (4, 5, 3)
    assert cc.jacobian(q).shape == (4, 5, 2, 2)
    assert cc.inverse(cc.tip_mm(q)[..., :2]).shape == (4, 5, 2)


def test_arc_length_preserved():
    pts = cc.backbone_mm(np.array([3.0, -2.0]), n_points=2001)
    length = np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    assert length == pytest.approx(cc.L_MM, rel=1e-6)


def test_bend_direction_follows_cable_pulls():
    assert cc.tip_mm(np.array([1.0, 0.0]))[0] > 0
    assert cc.tip_mm(np.array([-1.0, 0.0]))[0] < 0
    assert cc.tip_mm(np.array([0.0, 1.0]))[1] > 0
    assert cc.tip_mm(np.array([0.0, -1.0]))[1] < 0


def test_inverse_round_trip_and_range():
    rng = np.random.default_rng(1)
    q = rng.uniform(-3.5, 3.5, size=(50, 2))
    assert np.allclose(cc.inverse(cc.tip_mm(q)[:, :2]), q, atol=1e-9)
    with pytest.raises(ValueError, match="reachable"):
        cc.inverse(np.array([40.0, 0.0]))


def test_paper_magnitudes():
    # DESIGN 3.1: ~4.6 mm of tip per mm of cable near straight, 19.1 mm off axis at 90 deg
    assert cc.jacobian(np.zeros(2))[0, 0] == pytest.approx(4.615, abs=0.01)
    assert cc.tip_mm(np.array([np.pi / 2 * cc.R_MM, 0]))[0] == pytest.approx(19.1, abs=0.05)
