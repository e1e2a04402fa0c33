"""Hardware twin: derivatives, limits, symmetry, Newton, loads, bad input, determinism."""

import numpy as np
import pytest

from madqn.plant import make_plant
from madqn.robot import cc, chain, geometry
from madqn.robot.scene import Foam
from madqn.robot.twin import TwinPlant

twin = TwinPlant.from_params  # flat parameter names, as make_plant("twin", ...)

KJ, GAP, DISK, R = 63.6, 30.0 / 16 - 0.8, 0.8, 3.25


def _setup(contact: str):
    rng = np.random.default_rng(3)
    par = np.array([GAP, DISK, R, 20 * KJ, np.deg2rad(15), 30.0, 1.0 / 30.0])
    F = np.zeros((17, 3))
    F[1:] = rng.normal(0, 0.05, (16, 3))
    F[16] += (0, 0.294, 0)
    fa = (Foam(origin_mm=(0.0, 2.0, 25.0), k_N_per_mm=0.2).array() if contact == "foam"
          else chain.NO_FOAM)
    theta = rng.uniform(-0.2, 0.2, 16)
    theta[3] = 0.3  # beyond the soft stop
    u = chain.motor_pulls(np.array([1.5, -0.7]))
    rod = chain.NO_ROD.copy()
    if contact == "rod":  # disk 8 pressed 0.3 mm into a rod pushing along an oblique n
        n = np.array([-1.0, -0.5, 0.2]) / np.linalg.norm([-1.0, -0.5, 0.2])
        p8 = chain.kinematics(theta, GAP, DISK, np.zeros(16))[0][8]
        rod[0, :2], rod[1], rod[2] = (20.0, 8), n, p8 + 0.3 * n
    return theta, par, u, F, fa, rod


@pytest.mark.parametrize("contact", ["none", "foam", "rod"])
def test_gradient_and_hessian_match_finite_differences(contact):
    theta, par, u, F, fa, rod = _setup(contact)
    args = (np.full(16, KJ), np.zeros(16), par, np.zeros(16), u, np.full(4, 0.9), F, fa, rod)
    _, g, H, _ = chain.energy_terms(theta, args[0], *args[1:], True)
    eps = 1e-6
    g_fd, H_fd = np.zeros(16), np.zeros((16, 16))
    for j in range(16):
        d = np.zeros(16)
        d[j] = eps
        ep, gp, _, _ = chain.energy_terms(theta + d, args[0], *args[1:], False)
        em, gm, _, _ = chain.energy_terms(theta - d, args[0], *args[1:], False)
        g_fd[j] = (ep - em) / (2 * eps)
        H_fd[:, j] = (gp - gm) / (2 * eps)
    assert np.allclose(g, g_fd, rtol=1e-6, atol=1e-5)
    assert np.allclose(H, H_fd, rtol=1e-5, atol=1e-4)
    assert np.allclose(H, H.T)


def test_stiff_cables_reproduce_geometric_chain():
    ch = chain.Chain(np.full(16, KJ), GAP, DISK, R, k_cable_N_per_mm=1e6, pretension_N=1e-3)
    for q in ([1.0, 0.0], [2.0, 3.0], [-3.5, 1.0]):
        q = np.array(q)
        pts, _ = ch.solve(chain.motor_pulls(q), np.zeros((17, 3)))
        ref = chain.kinematics(geometry.geometric_angles(q, 16, GAP, R), GAP, DISK, np.zeros(16))[0]
        assert np.max(np.abs(pts[-1] - ref[-1])) < 0.01


def test_mirror_symmetry():
    pl = twin(effects=False, gravity=(0, 0, 0))
    for q in ([2.0, 1.0], [0.5, -3.0]):
        q = np.array(q)
        a, b = [], []
        for sgn, out in ((1, a), (-1, b)):
            pl.reset()
            pl.step(sgn * q)
            out.append(pl.last.true_tip_mm)
        assert np.allclose(a[0][:2], -b[0][:2], atol=1e-6) and np.isclose(a[0][2], b[0][2])


def test_newton_cold_and_warm():
    ch = chain.Chain(np.full(16, KJ), GAP, DISK, R, 30.0, 1.0)
    F = np.zeros((17, 3))
    F[16, 1] = 0.294
    q = np.array([3.0, 2.0])
    ch.solve(chain.motor_pulls(q), F)
    assert ch.iterations < 40
    for _ in range(20):
        q = q + np.array([0.2, -0.1])
        ch.solve(chain.motor_pulls(q), F)
        assert ch.iterations <= 5


def test_newton_out_of_budget_continues_before_giving_up():
    F = np.zeros((17, 3))
    F[16, 1] = 0.294
    u = chain.motor_pulls(np.array([3.0, 2.0]))
    full = chain.Chain(np.full(16, KJ), GAP, DISK, R, 30.0, 1.0)
    full.solve(u, F)
    need = full.iterations
    short = chain.Chain(np.full(16, KJ), GAP, DISK, R, 30.0, 1.0, max_iter=need - 2)
    short.solve(u, F)  # runs out, continues from where it stopped
    assert short.iterations == need and np.allclose(short.theta, full.theta, atol=1e-9)
    tiny = chain.Chain(np.full(16, KJ), GAP, DISK, R, 30.0, 1.0,
                       max_iter=need // (chain.RETRY_FACTOR + 2))
    with pytest.raises(RuntimeError, match="did not converge"):
        tiny.solve(u, F)
    assert np.all(tiny.theta == 0.0)  # the previous solution is kept


def test_forced_newton_failure_raises():
    pl = twin(effects=False, gravity=(0, 0, 0), max_newton_iter=1)
    pl.reset()  # straight and unloaded: converged before the first iteration
    pl.chain.max_iter = 0  # no iterations at all, and none to continue with
    with pytest.raises(RuntimeError, match="did not converge"):
        pl.step(np.array([2.0, 2.0]))


def test_no_load_tip_close_to_cc_across_workspace():
    pl = twin(effects=False, gravity=(0, 0, 0))  # no load: not even self weight
    worst = 0.0
    for ang in np.linspace(0, 2 * np.pi, 8, endpoint=False):
        for bend_deg in (20, 45, 70, 90):
            q = cc.R_MM * np.deg2rad(bend_deg) * 0.999 * np.array([np.cos(ang), np.sin(ang)])
            pl.reset()
            pl.step(q)
            worst = max(worst, np.linalg.norm(pl.last.true_tip_mm - cc.tip_mm(q)))
    assert 0.3 < worst < 1.5  # the chain is not an arc, but close to one


def test_payload_deflects_along_gravity():
    q = np.array([2.0, 1.6])
    tips = {}
    for g in (0.0, 30.0):
        pl = twin(effects=False, payload_g=g)
        pl.reset()
        tips[g] = pl.step(q).true_tip_mm
    d = tips[30.0] - tips[0.0]
    assert 0.6 < np.linalg.norm(d) < 3.0
    assert d[1] > 0.8 * np.linalg.norm(d)  # mostly along +y gravity


def test_rod_push_gives_commanded_force_and_moves_tip():
    pl = twin(scene="rod", effects=False, rod_contacts_s=((0.5, 2.0),), rod_force_N=2.0,
                   rod_mode="force")
    pl.reset()
    q = np.array([2.0, 0.0])
    pl.step(q)
    free_tip = pl.last.true_tip_mm
    forces = [pl.step(np.zeros(2)).contact_N for _ in range(20)]
    assert max(forces) == pytest.approx(2.0) and forces[0] < 2.0  # ramped, then 2 N
    assert np.linalg.norm(pl.last.true_tip_mm - free_tip) > 2.0
    scene = pl.describe_scene()
    assert scene["rod"]["active"] and scene["rod"]["force_N"] == pytest.approx(2.0)


def test_foam_contact_forces_plausible():
    pl = twin(scene="foam", effects=False)
    pl.reset()
    for _ in range(60):  # CC-Jacobian servo toward (0, 16) mm
        e = np.array([0.0, 16.0]) - pl.last.true_tip_mm[:2]
        pl.step(np.clip(np.linalg.solve(cc.jacobian(pl.q_mm), e) * 0.5, -0.2, 0.2))
    assert 0.05 < pl.last.contact_N < 1.0
    assert pl.describe_scene()["foam"]["amplitude_mm"] == 3.0


def test_unknown_scene_lists_valid_names():
    with pytest.raises(ValueError, match="free, foam, rod"):
        twin(scene="water")


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [np.inf, 1.0], [1e9, -1e9]])
def test_bad_commands_never_nan(bad):
    pl = make_plant("twin", scene="foam")
    pl.reset(seed=1)
    pl.step(np.array([0.2, 0.2]))
    before = pl.q_mm.copy()
    obs = pl.step(np.array(bad))
    assert np.all(np.isfinite(obs.tip_mm)) and np.all(np.isfinite(obs.q_mm))
    if not np.all(np.isfinite(bad)):
        assert obs.refused and np.array_equal(obs.q_mm, before)
    else:
        assert obs.clamped and np.abs(obs.q_mm).max() <= pl.q_limit_mm + 1e-12  # per motor


def test_same_seed_same_observations():
    runs = []
    for _ in range(2):
        pl = twin(payload_g=10.0, dropout_p=0.2)
        obs = [pl.reset(seed=7).tip_mm]
        obs += [pl.step(np.array([0.1, 0.05])).tip_mm for _ in range(20)]
        runs.append(np.array(obs))
    assert np.array_equal(runs[0], runs[1])
    pl = twin(payload_g=10.0, dropout_p=0.2)
    other = [pl.reset(seed=8).tip_mm] + [pl.step(np.array([0.1, 0.05])).tip_mm for _ in range(20)]
    assert not np.array_equal(runs[0], np.array(other))


def test_flat_names_route_to_the_parameter_groups():
    """make_plant("twin", ...) takes flat names; each lands in its dataclass."""
    from madqn.robot.effects import EffectsConfig
    from madqn.robot.twin import NylonParams, SceneParams, SolverParams, twin_params

    robot, scene, effects, solver = twin_params(rod_d_mm=0.9, payload_g=10.0, backlash_mm=0.2,
                                                max_newton_iter=7)
    assert robot == NylonParams(rod_d_mm=0.9) and scene == SceneParams(payload_g=10.0)
    assert effects == EffectsConfig(backlash_mm=0.2) and solver == SolverParams(max_newton_iter=7)
    assert twin_params(effects=False, noise_mm=0.1)[2] == EffectsConfig.off().__class__(
        **{**EffectsConfig.off().__dict__, "noise_mm": 0.1})
    pl = make_plant("twin", rod_d_mm=0.9, payload_g=10.0)
    assert isinstance(pl, TwinPlant) and pl.params.rod_d_mm == 0.9
    assert pl.k_joint_Nmm_per_rad == NylonParams(rod_d_mm=0.9).k_joint_Nmm_per_rad
    with pytest.raises(TypeError, match="valid names"):
        make_plant("twin", rod_diameter_mm=0.9)
