"""The scenes are reachable as the paper needs them, checked by a plain servo on the
noiseless models before any learner runs (docs/readings.md, items 5-8)."""

import numpy as np
import pytest

from madqn.agents import KMOC
from madqn.plant import make_plant
from madqn.robot.notched import NitinolPlant
from madqn.robot.probe import reach_pulls
from madqn.task import circle, line
from pipeline.stages.common import path_of

NOISELESS = dict(effects=False)


def servo(plant, path_mm: np.ndarray, kmoc: KMOC | None = None):
    """KMOC on the true tip along ``path_mm`` (T, 2); returns (errors (T,), contacts (T,))."""
    ctrl = kmoc or KMOC(gain=0.5, length_mm=getattr(plant, "length_mm", 30.0),
                        r_mm=plant.r_mm)
    obs = plant.reset(seed=0)
    errs, contacts = [], []
    for target in path_mm:
        dq = ctrl.act((target - obs.true_tip_mm[:2])[None], obs.q_mm[None])[0]
        obs = plant.step(dq)
        errs.append(np.hypot(*(target - obs.true_tip_mm[:2])))
        contacts.append(obs.contact_N)
    return np.array(errs), np.array(contacts)


@pytest.mark.parametrize("target", [(0.0, 8.0), (0.0, 16.0), (10.0, 16.0)])
def test_every_foam_target_is_reachable_while_pressing_the_foam(target):
    errs, contacts = servo(make_plant("twin", scene="foam", **NOISELESS), np.tile(target, (300, 1)))
    assert errs[-20:].max() < 0.05  # held at the target
    assert contacts[-1] > 0.05  # and pressing the foam


def test_foam_targets_press_with_varying_force():
    final = [servo(make_plant("twin", scene="foam", **NOISELESS), np.tile(t, (300, 1)))[1][-1]
             for t in [(0.0, 8.0), (0.0, 16.0), (10.0, 16.0)]]
    assert max(final) > 3 * min(final)  # "varying degree of forces"


@pytest.mark.parametrize("y_mm", [10.0, 12.0])
def test_foam_lines_are_followed_in_contact(y_mm):
    path = np.concatenate([np.tile((-15.0, y_mm), (200, 1)),
                           line((-15.0, y_mm), (15.0, y_mm), duration_s=30.0)])
    errs, contacts = servo(make_plant("twin", scene="foam", **NOISELESS), path)
    assert errs[200:].max() < 0.25
    assert (contacts[200:] > 0.01).mean() > 0.5  # across the foam's peaks and valleys


def test_rod_presses_with_the_reported_2_N_while_the_robot_moves():
    plant = make_plant("twin", scene="rod", rod_contacts_s=((5.0, 20.0),), rod_ramp_s=1.0,
                      **NOISELESS)
    path = circle(center_mm=(8.0, 8.0), radius_mm=4.0, period_s=20.0, loops=1.5)
    errs, contacts = servo(plant, np.concatenate([np.tile(path[0], (100, 1)), path]))
    t_s = np.arange(1, len(contacts) + 1) * plant.dt_s
    hold = (t_s > 6.5) & (t_s < 24.0)
    assert np.all(np.abs(contacts[hold] - 2.0) < 0.05)
    assert contacts[t_s > 26.0].max() < 1e-9  # receded


def test_nitinol_kmoc_model_is_the_tube_not_the_nylon_robot():
    plant = NitinolPlant(payload_g=10.0, noise_mm=0.0)
    assert plant.length_mm == pytest.approx(16 * 1.5) and plant.r_mm == pytest.approx(0.8)


def test_nitinol_paths_lie_in_the_tubes_verified_reach_at_10_g(make_cfg):
    """Every 50th point of each configured path (16 per path) has cable pulls, inside the
    tube's travel, that hold the noiseless tip within 0.1 mm (the tracker's noise) at 10 g;
    the training target likewise at 0 g."""
    opts = make_cfg().nitinol
    tube = dict(opts.robot, noise_mm=0.0)
    travel = NitinolPlant(**tube).q_limit_mm
    points = np.concatenate([path_of(opts.paths[s])[::50] for s in opts.shapes])
    pulls, misses = reach_pulls(lambda: NitinolPlant(payload_g=float(opts.payload_g), **tube),
                                points, travel)
    assert len(points) == 16 * len(opts.shapes)
    assert np.all(np.abs(pulls) <= travel) and misses.max() < 0.1, misses.round(3)
    _, miss = reach_pulls(lambda: NitinolPlant(payload_g=0.0, **tube), [opts.target_mm], travel,
                          grid=13)
    assert miss[0] < 0.1


def test_nitinol_stops_not_travel_bound_the_reach():
    """At full travel on one axis the notches cut on the pulled side sit at their closing
    stop, h / (OD/2 + y_na) = 18.6 deg (docs/models.md)."""
    plant = NitinolPlant(payload_g=0.0, noise_mm=0.0)
    assert plant.stop_deg == pytest.approx(np.rad2deg(0.65 / (1.1 + plant.ybar_mm)))
    plant.reset(seed=0)
    for _ in range(50):
        plant.step(np.array([plant.q_limit_mm / 50, 0.0]))
    closed = np.rad2deg(plant.chain.theta[0::4])  # pitch notches cut at +x
    assert np.all(closed > plant.stop_deg - 0.5), closed
