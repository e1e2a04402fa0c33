"""plant=mujoco, the dynamic twin: the same robot as the chain (statics), its numerics
(convergence at the prior's corners), the quasi-static limit of KMOC, the Plant interface.
docs/models.md, "The dynamic twin"."""

from dataclasses import fields
from pathlib import Path

import mujoco
import numpy as np
import pytest

from madqn.agents import KMOC
from madqn.metrics import rms
from madqn.plant import make_plant
from madqn.robot.chain import ROD_ROWS, motor_pulls
from madqn.robot.mujoco_model import DynamicParams, cable_ctrl_m
from madqn.robot.mujoco_plant import MujocoPlant
from madqn.robot.mujoco_probe import step_response
from madqn.run import run_trajectory
from madqn.task import circle

# twelve pulls (pitch, yaw) mm up to the 7 mm travel: each axis alone both ways, diagonals,
# and uneven mixes, the stops engaged at the full pulls; each from the straight robot
PULLS_MM = [(2.0, 0.0), (7.0, 0.0), (-7.0, 0.0), (0.0, 4.0), (0.0, 7.0), (0.0, -7.0),
            (3.5, 3.5), (7.0, 7.0), (-7.0, 7.0), (5.0, -2.0), (-2.5, -6.0), (1.0, 6.5)]
# a heavy damping settles the statics fast; damping and the step (stable there) do not move
# the equilibrium
SETTLE = dict(effects=False, payload_rigid=True, damping_Nmm_s_per_rad=3.0, timestep_s=5e-4)
LIGHT_STIFF = dict(disk_g=0.035, k_cable_N_per_mm=60.0)  # the prior's corner


def settle(plant: MujocoPlant, max_periods: int = 60, tol_rad_s: float = 1e-6) -> np.ndarray:
    """Hold the command until every joint is still; the tip (3,) mm."""
    for _ in range(max_periods):
        obs = plant.step([0.0, 0.0])
        if np.abs(plant.data.qvel).max() < tol_rad_s:
            return obs.true_tip_mm
    raise AssertionError(f"not settled in {max_periods} periods")


@pytest.mark.parametrize("payload_g", [0.0, 10.0, 30.0])
def test_settled_robot_is_the_chain_statics(payload_g):
    dyn = make_plant("mujoco", payload_g=payload_g, **SETTLE)
    twin = make_plant("twin", effects=False, payload_g=payload_g)
    worst = 0.0
    for q in PULLS_MM:
        dyn.reset(seed=0)
        twin.reset(seed=0)
        dyn.step(q)
        tip = settle(dyn)
        worst = max(worst, float(np.abs(tip - twin.step(q).true_tip_mm).max()))
    assert worst < 0.1, f"max tip difference {worst:.3g} mm at {payload_g} g"
    assert worst < 1e-4  # what it is (3e-6 mm): the residual motion of the settling


def test_rest_pose_is_the_chain_rest_pose_hung_or_rigid():
    for rigid in (True, False):
        dyn = make_plant("mujoco", effects=False, payload_g=30.0, payload_rigid=rigid)
        twin = make_plant("twin", effects=False, payload_g=30.0)
        a, b = dyn.reset(seed=0).true_tip_mm, twin.reset(seed=0).true_tip_mm
        assert np.abs(a - b).max() < 1e-9
        assert np.abs(dyn.data.qacc).max() < 1e-3  # at rest: the chain's pose is MuJoCo's


def _circle_tips(timestep_s: float, **params) -> np.ndarray:
    """Tip (T, 3) mm each period on a cable-space circle (centre (0, 4) mm, radius 2 mm,
    0.2 mm a period at most) that reaches the stops, effects off."""
    plant = make_plant("mujoco", effects=False, timestep_s=timestep_s, **params)
    plant.reset(seed=0)
    k = np.arange(64)
    path = np.stack([2.0 * np.cos(k / 20.0), 4.0 + 2.0 * np.sin(k / 20.0)], 1)
    return np.array([plant.step(np.clip(q - plant.q_mm, -0.2, 0.2)).true_tip_mm
                     for q in path])


@pytest.mark.parametrize("payload", [dict(), dict(payload_g=30.0),
                                     dict(payload_g=30.0, payload_rigid=True)])
def test_halving_the_step_moves_the_tip_under_10_um_at_the_corner(payload):
    # the reference: half the step, the cables linearised every substep (the spatial
    # tendons' forces, test below); the run: the default step and cable updates
    h = DynamicParams().timestep_s
    a = _circle_tips(h, **LIGHT_STIFF, **payload)
    b = _circle_tips(h / 2, cable_update_substeps=1, **LIGHT_STIFF, **payload)
    assert np.abs(a - b).max() < 0.01


def test_linearised_cables_are_the_spatial_tendons_at_the_linearisation_pose():
    plant = make_plant("mujoco", effects=False, payload_g=10.0, **LIGHT_STIFF)
    plant.reset(seed=0)
    spatial = mujoco.MjModel.from_xml_string(plant.mjcf_xml)
    exact = mujoco.MjData(spatial)
    rng = np.random.default_rng(0)
    n = plant.n_disks
    for _ in range(3):  # bent poses past the stops, both ways
        theta = rng.uniform(-0.3, 0.3, n)
        plant.data.qpos[:n] = exact.qpos[:n] = theta
        plant.data.qvel[:n] = exact.qvel[:n] = rng.normal(0.0, 1.0, n)
        ctrl = cable_ctrl_m(plant.params, motor_pulls(np.array([2.0, -1.0])))
        plant.set_cables(ctrl)
        exact.ctrl[:4] = ctrl
        mujoco.mj_forward(plant.model, plant.data)
        mujoco.mj_forward(spatial, exact)
        # the tensions (N) with their damping (speeds: the Jacobian), the joint torques (N m)
        assert np.abs(plant.data.actuator_force[:4] - exact.actuator_force[:4]).max() < 1e-9
        assert np.abs(plant.data.qfrc_actuator - exact.qfrc_actuator).max() < 1e-12
        assert exact.actuator_force[:4].min() < -0.1  # a cable taut


def _kmoc_rms(plant_name: str, seeds, **params) -> np.ndarray:
    """KMOC's RMS (mm) per seed over a slow path's track phase."""
    # a twenty-fourth of a 240 s circle (10 s of track): slow enough for the quasi-static
    # limit, short enough for the test
    path = circle(center_mm=(8.0, 8.0), radius_mm=5.0, period_s=240.0, loops=1 / 24)
    plants = [make_plant(plant_name, **params) for _ in seeds]
    res = run_trajectory(plants, KMOC(n_seeds=len(seeds)), path, lead_in_steps=100,
                         progress=False, seeds=list(seeds))
    track = res.steps[res.steps.phase == "track"]
    return np.array([rms(track[track.seed == s].error_mm) for s in sorted(track.seed.unique())])


def test_kmoc_quasi_static_limit_agrees_on_the_two_engines():
    # the same robot on both: the capstan off (a stiffness factor on the twin, a friction on
    # MuJoCo: two models of one loss), noise, bias, dropout and backlash on, 30 g rigid
    common = dict(payload_g=30.0, capstan_mu=0.0)
    seeds = (0, 1, 2)
    twin = _kmoc_rms("twin", seeds, **common)
    dyn = _kmoc_rms("mujoco", seeds, payload_rigid=True, **common)
    spread = max(np.ptp(twin), np.ptp(dyn))
    print(f"KMOC RMS mm, twin {np.round(twin, 4)}, mujoco {np.round(dyn, 4)}")
    assert abs(dyn.mean() - twin.mean()) <= spread, (twin, dyn)


def test_plant_interface_guard_reset_and_registry():
    p = make_plant("mujoco", payload_g=10.0)
    assert isinstance(p, MujocoPlant) and p.per_motor and p.q_limit_mm == 7.0
    first = p.reset(seed=3)
    assert first.t_s == 0.0 and first.tip_mm.shape == (3,)
    p.step([0.3, -0.2])
    refused = p.step([np.nan, 0.0])
    assert refused.refused and np.allclose(refused.q_mm, [0.3, -0.2])
    clamped = p.step([1e9, -1e9])
    assert clamped.clamped and np.allclose(clamped.q_mm, [7.0, -7.0])
    run = [p.step([0.2, 0.1]).tip_mm for _ in range(5)]  # capstan friction builds up
    again = p.reset(seed=3)
    assert np.array_equal(again.tip_mm, first.tip_mm) and again.t_s == 0.0
    p.step([0.3, -0.2])
    p.step([np.nan, 0.0])
    p.step([1e9, -1e9])
    assert all(np.array_equal(p.step([0.2, 0.1]).tip_mm, tip) for tip in run)  # a reset
    # forgets everything: the same seed and commands give the same bits
    assert np.allclose(p.home().q_mm, 0.0)
    model = mujoco.MjModel.from_xml_string(p.mjcf_xml)  # the viewer's file is a model
    assert model.nbody == 16 + 2 and model.ntendon == 4
    assert set(DynamicParams.__dataclass_fields__) <= set(MujocoPlant.parameter_defaults())


def test_latency_switches_within_the_period():
    # 25 ms = half a period: the new command acts for the second half of the period only,
    # so the tip is where the undelayed robot is half a period after the command
    half = make_plant("mujoco", effects=False, latency_ms=25.0)
    ref = make_plant("mujoco", effects=False)
    half.reset(seed=0)
    ref.reset(seed=0)
    tip = half.step([1.0, 0.0]).true_tip_mm
    ref.set_cables(cable_ctrl_m(ref.params, motor_pulls(np.array([1.0, 0.0]))))
    ref.advance(ref.n_substeps // 2)
    assert np.abs(tip - ref.backbone_mm()[-1]).max() < 1e-6  # the first half: at rest
    assert np.abs(tip - ref.reset(seed=0).true_tip_mm).max() > 0.1  # it did move


def test_foam_settles_on_the_chain_statics():
    dyn = make_plant("mujoco", scene="foam", **SETTLE)
    twin = make_plant("twin", effects=False, scene="foam")
    assert np.abs(dyn.reset(seed=0).true_tip_mm - twin.reset(seed=0).true_tip_mm).max() < 1e-9
    for q in ((0.0, 3.0), (-2.0, 6.0)):  # pressing the foam 0.35 N and 0.98 N
        dyn.reset(seed=0)
        twin.reset(seed=0)
        dyn.step(q)
        tip, expected = settle(dyn), twin.step(q)
        assert np.abs(tip - expected.true_tip_mm).max() < 1e-4
        assert dyn.last.contact_N == pytest.approx(expected.contact_N, abs=1e-6)
        assert expected.contact_N > 0.3


def test_held_rod_settles_on_the_chain_statics_against_the_same_plane():
    # the held rod's plane is where the dynamic disk was when the push reached 2 N; against
    # that plane the settled robot is the chain's statics with the same flat-ended rod
    rod = dict(scene="rod", rod_mode="position", rod_contacts_s=((0.2, 100.0),))
    dyn = make_plant("mujoco", payload_g=30.0, **rod, **SETTLE)
    twin = make_plant("twin", effects=False, payload_g=30.0, **rod)
    dyn.reset(seed=0)
    twin.reset(seed=0)
    weights = twin.scene.loads(0.0, twin.n_disks, twin.disk_g)[0]
    for q in ((3.0, 1.0), (-1.0, 2.0)):
        dyn.step(np.asarray(q) - dyn.q_mm)
        tip = settle(dyn)
        arr = np.zeros((ROD_ROWS, 3))
        arr[0, :2] = dyn.rod.k_N_per_mm, dyn.scene.rod_disk
        arr[1], arr[2] = dyn.rod.normal, dyn.rod.plane
        pts, _ = twin.chain.solve(motor_pulls(dyn.q_mm), weights, rod=arr)
        assert np.abs(tip - pts[-1]).max() < 1e-4
        assert dyn.last.contact_N > 0.3  # pressed against the rod


def test_force_rod_settles_on_the_chain_statics():
    rod = dict(scene="rod", rod_mode="force", rod_contacts_s=((0.0, 1e9),), rod_ramp_s=0.0)
    dyn = make_plant("mujoco", payload_g=10.0, **rod, **SETTLE)
    twin = make_plant("twin", effects=False, payload_g=10.0, **rod)
    for q in ((3.0, 1.0), (-2.0, -4.0)):
        dyn.reset(seed=0)
        twin.reset(seed=0)
        obs = dyn.step(q)
        expected = twin.step(q)
        assert np.abs(settle(dyn) - expected.true_tip_mm).max() < 1e-4
        assert obs.contact_N == pytest.approx(expected.contact_N) == pytest.approx(2.0)


def test_step_response_swings_near_the_hand_estimate():
    r = step_response(string_mm=10.0, duration_s=1.5)
    assert r.t_s.shape == (r.tip_mm.shape[0],) and r.tip_mm.shape[1] == 3
    assert r.overshoot > 0.0 and 0.0 < r.settling_s < 1.5
    assert abs(r.swing_hz / r.swing_hz_estimate - 1.0) < 0.2
    assert np.abs(r.tip_mm[-1] - r.final_mm).max() < 0.05  # it settles on the chain's statics


def test_models_md_states_the_dynamic_defaults():
    text = (Path(__file__).parents[1] / "docs" / "models.md").read_text()
    section = text.split("\n## The dynamic twin", 1)[1].split("\n## ", 1)[0]
    stated = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| `") and len(cells) >= 2:
            names = [n.strip(" `") for n in cells[0].split(",")]
            for name, value in zip(names, cells[1].split(","), strict=False):
                stated[name] = value.strip()
    for f in fields(DynamicParams):
        assert f.name in stated, f"docs/models.md's dynamic table lacks {f.name}"
        value = stated[f.name]
        if isinstance(f.default, bool) or isinstance(f.default, str):
            assert value == str(f.default), f.name
        else:
            assert float(value) == f.default, f.name
