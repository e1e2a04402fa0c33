"""Stacked conditions (madqn.run.run_stacked): each condition gets exactly what it gets alone."""

import numpy as np
import pandas as pd
import pytest
import torch

from madqn.agents import KMOC, MADQN, SingleDQN
from madqn.agents.base import Controller
from madqn.robot.cc import CCPlant
from madqn.run import Condition, run_episodes, run_stacked, run_trajectory
from madqn.shield import OFF, ShieldConfig
from madqn.task import circle

torch.set_num_threads(1)
# small enough to learn within a short run, so stacking is tested while learning
FAST = {"hidden": (32, 32, 32), "learning_starts": 20, "batch_size": 16, "buffer_size": 500}


class ListRecorder:
    def __init__(self):
        self.steps, self.episodes = [], []

    def on_step(self, row, obs):
        self.steps.append(row)

    def on_episode(self, row):
        self.episodes.append(row)


def _equal(a, b):
    pd.testing.assert_frame_equal(a.steps, b.steps)
    pd.testing.assert_frame_equal(a.episodes.drop(columns="wall_s"),
                                  b.episodes.drop(columns="wall_s"))


def _madqn(seeds):
    return MADQN(n_seeds=len(seeds), seed=seeds, **FAST)


def test_stacked_point_episodes_equal_each_condition_alone():
    specs = [([0, 1], [10.0, -10.0], ShieldConfig()), ([0, 1], [5.0, 8.0], OFF),
             ([7], [-6.0, 4.0], ShieldConfig(K_mm=1.0))]
    alone = [run_episodes([CCPlant() for _ in s], _madqn(s), t, 2, shield=sh, seeds=s,
                          max_steps=30) for s, t, sh in specs]
    recorders = [ListRecorder() for _ in specs]
    conds = [Condition([CCPlant() for _ in s], _madqn(s), np.array(t), sh, rec, s)
             for (s, t, sh), rec in zip(specs, recorders, strict=True)]
    stacked = run_stacked(run_episodes, conds, max_slots=8, n_episodes=2, max_steps=30)
    assert len(stacked) == 3
    for one, both, rec in zip(alone, stacked, recorders, strict=True):
        _equal(one, both)
        assert len(rec.steps) == len(one.steps) and len(rec.episodes) == len(one.episodes)
        assert [r["step"] for r in rec.steps] == one.steps["step"].tolist()


def test_stacked_trajectories_of_different_lengths_equal_each_alone():
    paths = [circle(period_s=1.5), circle(radius_mm=4.0, period_s=2.25)]
    shields = [ShieldConfig(), OFF]
    alone = [run_trajectory([CCPlant(), CCPlant()], _madqn([3, 4]), p, shield=sh, seeds=[3, 4],
                            lead_in_steps=15) for p, sh in zip(paths, shields, strict=True)]
    conds = [Condition([CCPlant(), CCPlant()], _madqn([3, 4]), p, sh, seeds=[3, 4])
             for p, sh in zip(paths, shields, strict=True)]
    stacked = run_stacked(run_trajectory, conds, max_slots=4, lead_in_steps=15)
    for one, both, path in zip(alone, stacked, paths, strict=True):
        _equal(one, both)
        # each condition tracked its own path to its end: two seeds, every sample once
        assert (both.steps["phase"] == "track").sum() == 2 * len(path)


def test_passes_group_by_kind_config_and_slot_cap():
    calls = []

    def spy(plants, ctrl, goal, **kw):
        calls.append((ctrl.kind, ctrl.n_seeds))
        return run_episodes(plants, ctrl, goal, **kw)

    def cond(ctrl):
        return Condition([CCPlant() for _ in range(ctrl.n_seeds)], ctrl, np.array([8.0, 8.0]))

    def madqn(i, **hyper):
        return MADQN(n_seeds=2, seed=[2 * i, 2 * i + 1], **{**FAST, **hyper})

    conds = [cond(madqn(0)), cond(KMOC(n_seeds=2, seed=[2, 3])), cond(madqn(2)),
             cond(KMOC(n_seeds=2, seed=[6, 7])), cond(madqn(4)), cond(madqn(5, gamma=0.9))]
    out = run_stacked(spy, conds, max_slots=4, n_episodes=1, max_steps=5)
    # passes in the order of their first condition; results back in the given order
    assert calls == [("madqn", 4), ("kmoc", 4), ("madqn", 2), ("madqn", 2)]
    assert [sorted(r.episodes["seed"]) for r in out] == [[2 * i, 2 * i + 1] for i in range(6)]
    calls.clear()
    run_stacked(spy, conds[:3], n_episodes=1, max_steps=5)  # no cap: one pass per condition
    assert calls == [("madqn", 2), ("kmoc", 2), ("madqn", 2)]


def test_controller_stack_keeps_each_slot_and_refuses_mixed_configs():
    a, b = _madqn([0, 1]), SingleDQN(n_seeds=1, seed=[5], **FAST)
    both = Controller.stack([a, _madqn([9])])
    assert both.n_seeds == 3 and both.seeds == [0, 1, 9]
    one, got = a.seed_state(1)["rows"], both.seed_state(1)["rows"]
    for x, y in zip([*one["params"], *one["replay"].values()],
                    [*got["params"], *got["replay"].values()], strict=True):
        assert torch.equal(x, y)
    assert one["explore_rng"] == got["explore_rng"] and one["replay_rng"] == got["replay_rng"]
    with pytest.raises(ValueError, match="one kind and config"):
        Controller.stack([a, b])
    with pytest.raises(ValueError, match="at least one"):
        Controller.stack([])


def test_per_slot_arguments_are_checked():
    ctrl = _madqn([0, 1])
    with pytest.raises(ValueError, match="shield configs"):
        run_episodes([CCPlant(), CCPlant()], ctrl, [1.0, 1.0], 1, shield=[OFF], max_steps=3)
    with pytest.raises(ValueError, match="recorders"):
        run_episodes([CCPlant(), CCPlant()], ctrl, [1.0, 1.0], 1, recorder=[None], max_steps=3)
    with pytest.raises(ValueError, match="paths"):
        run_trajectory([CCPlant(), CCPlant()], ctrl, [circle(period_s=0.25)], lead_in_steps=0)


def test_stack_speed_benchmark_runs_and_reports_ratios():
    import json
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).parents[1] / "benchmarks" / "stack_speed.py"
    out = subprocess.run([sys.executable, str(script), "--conditions", "2", "--seeds", "1",
                          "--steps", "25", "--slots", "2", "--rounds", "1", "--json"],
                         capture_output=True, text=True, check=True, timeout=600)
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["steps"] == 2 * 1 * 25 and report["stacked_2_ratio"] > 0
