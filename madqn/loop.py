"""The control loop's machinery, shared by point episodes and trajectories (:mod:`madqn.run`).

:class:`ControlLoop` runs one control step of S plants and one S-seed controller (act, shield
and step the plants, learn, log the rows); :class:`EpisodeStats` keeps each seed slot's
per-episode statistics; :class:`RunResult` holds the rows. Column meanings: see
:mod:`madqn.run`.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pandas as pd

from madqn.agents.base import Controller
from madqn.plant import Observation, Plant
from madqn.shield import ShieldConfig
from madqn.step import control_step, measured_tips

STEP_COLUMNS = [
    "seed", "episode", "step", "t_s", "phase", "target_x_mm", "target_y_mm", "tip_x_mm",
    "tip_y_mm", "tip_z_mm", "true_tip_x_mm", "true_tip_y_mm", "error_mm", "delta_x_mm",
    "delta_y_mm", "chosen_pitch_mm", "chosen_yaw_mm", "action_pitch_mm", "action_yaw_mm",
    "boundary_pitch_mm", "boundary_yaw_mm", "reward_pitch", "reward_yaw", "q_pitch_mm",
    "q_yaw_mm", "contact_N", "payload_g", "epsilon",
]
# tail_error_mm: mean error over the episode's last TAIL_STEPS steps, a per-episode error
# that where a dithering cycle happens to stop cannot flip (final_error_mm can)
TAIL_STEPS = 10
EPISODE_COLUMNS = ["seed", "episode", "steps", "final_error_mm", "tail_error_mm", "mean_error_mm",
                   "reward_pitch", "reward_yaw", "terminated", "wall_s", "sim_s"]


@dataclass
class RunResult:
    """steps: one row per seed per control step; episodes: one row per seed per episode.

    step_slot, episode_slot: the seed slot of each row (for :meth:`split`)."""

    steps: pd.DataFrame
    episodes: pd.DataFrame
    step_slot: np.ndarray | None = field(default=None, repr=False)
    episode_slot: np.ndarray | None = field(default=None, repr=False)

    def split(self, sizes: Sequence[int]) -> list[RunResult]:
        """The results of consecutive groups of ``sizes`` seed slots, rows in run order."""
        out, start = [], 0
        for n in sizes:
            def part(frame, slot, lo=start, hi=start + n):
                keep = (slot >= lo) & (slot < hi)
                return frame[keep].reset_index(drop=True), slot[keep] - lo
            steps, step_slot = part(self.steps, self.step_slot)
            episodes, episode_slot = part(self.episodes, self.episode_slot)
            out.append(RunResult(steps, episodes, step_slot, episode_slot))
            start += n
        return out


class Recorder(Protocol):
    def on_step(self, row: dict, obs: Observation) -> None: ...

    def on_episode(self, row: dict) -> None: ...


@contextmanager
def progress_bar(progress: bool | None, total: int, what: str):
    """A rich progress bar on a terminal (not under ``CI=true``); yields ``advance(n)``."""
    if progress is None:
        progress = sys.stdout.isatty() and os.environ.get("CI", "").lower() != "true"
    if not progress:
        yield lambda n=1: None
        return
    from rich.progress import Progress

    with Progress(transient=True) as bar:
        task = bar.add_task(what, total=total)
        yield lambda n=1: bar.advance(task, n)


# Where a process's control loops spend their time, in s, summed over every loop it ran:
# acting, the plant steps (shield and guard included), the learner (storing and updating)
# and logging each step's row (MCAP included). Read by the pipeline's profile of a run
# (benchmarks/profile_run.py); reset with reset_loop_time().
LOOP_TIME_S: dict[str, float] = dict.fromkeys(("act", "plant", "learn", "log"), 0.0)


def reset_loop_time() -> dict[str, float]:
    """The loop time so far (:data:`LOOP_TIME_S`), then zero it."""
    spent = dict(LOOP_TIME_S)
    for k in LOOP_TIME_S:
        LOOP_TIME_S[k] = 0.0
    return spent


class ControlLoop:
    """Shared per-step machinery for point episodes and trajectories."""

    def __init__(self, plants: Sequence[Plant], controller: Controller,
                 shield: ShieldConfig | Sequence[ShieldConfig], learn: bool, explore: bool,
                 recorder: Recorder | Sequence[Recorder | None] | None,
                 seeds: Sequence[int] | None):
        if len(plants) != controller.n_seeds:
            raise ValueError(f"{len(plants)} plants for a controller of {controller.n_seeds} "
                             "seeds: need one plant per seed")
        reset_seeds = list(controller.seeds if seeds is None else seeds)
        if len(reset_seeds) != len(plants):
            raise ValueError(f"got {len(reset_seeds)} seeds for {len(plants)} plants")
        self.plants, self.ctrl, self.shield = list(plants), controller, shield
        self.learn, self.explore = learn, explore
        # one recorder per seed slot (stacked conditions log under their own tags)
        self.recorders = (list(recorder) if isinstance(recorder, (list, tuple))
                          else [recorder] * len(self.plants))
        if len(self.recorders) != len(self.plants):
            raise ValueError(f"{len(self.recorders)} recorders for {len(self.plants)} plants")
        self.seed_ids = reset_seeds
        controller.warm_up()  # before the first move: a robot's watchdog arms at its home
        self.obs = [p.reset(int(s)) for p, s in zip(self.plants, reset_seeds, strict=True)]
        self.rows: list[dict] = []
        self.episode_rows: list[dict] = []
        self.row_slot: list[int] = []
        self.episode_slot: list[int] = []

    def tips(self) -> np.ndarray:
        return measured_tips(self.obs)

    def step(self, target_mm: np.ndarray, active: np.ndarray, terminated_fn,
             episode: np.ndarray, step: np.ndarray, phase: Sequence[str]):
        """One control step for the active seeds; returns ``(error_mm (S,), rewards (S,2),
        terminated (S,), truncated (S,))``. ``terminated_fn(error) -> (term, trunc)``."""
        ctrl, clock = self.ctrl, time.perf_counter
        t0 = clock()
        delta = target_mm - self.tips()
        q = np.stack([o.q_mm for o in self.obs])
        eps = ctrl.epsilon
        tip = {"tip_mm": np.stack([o.tip_mm for o in self.obs])} if ctrl.wants_tip else {}
        out = ctrl.act(delta, q, explore=self.explore, active=active, target_mm=target_mm,
                       **tip)
        t1 = clock()
        st = control_step(self.plants, self.obs, target_mm, delta, out, ctrl.discrete,
                          self.shield, active, getattr(ctrl, "dq_max_mm", np.nan))
        t2 = clock()
        error, rewards = st.error_mm, st.rewards
        chosen, action, boundary = st.chosen_mm, st.action_mm, st.boundary_mm
        terminated, truncated = terminated_fn(error)
        if self.learn:
            ctrl.observe(delta, out, rewards, st.next_delta_mm, terminated, active)
            ctrl.learn(active)
        t3 = clock()
        for s in np.flatnonzero(active):
            o = self.obs[s]
            true_tip = o.true_tip_mm if o.true_tip_mm is not None else o.tip_mm
            row = {
                "seed": self.seed_ids[s], "episode": int(episode[s]), "step": int(step[s]),
                "t_s": o.t_s, "phase": phase[s],
                "target_x_mm": target_mm[s, 0], "target_y_mm": target_mm[s, 1],
                "tip_x_mm": o.tip_mm[0], "tip_y_mm": o.tip_mm[1], "tip_z_mm": o.tip_mm[2],
                "true_tip_x_mm": true_tip[0], "true_tip_y_mm": true_tip[1],
                "error_mm": error[s], "delta_x_mm": delta[s, 0], "delta_y_mm": delta[s, 1],
                "chosen_pitch_mm": chosen[s, 0], "chosen_yaw_mm": chosen[s, 1],
                "action_pitch_mm": action[s, 0], "action_yaw_mm": action[s, 1],
                "boundary_pitch_mm": boundary[s, 0], "boundary_yaw_mm": boundary[s, 1],
                "reward_pitch": rewards[s, 0], "reward_yaw": rewards[s, 1],
                "q_pitch_mm": o.q_mm[0], "q_yaw_mm": o.q_mm[1], "contact_N": o.contact_N,
                "payload_g": o.payload_g, "epsilon": float(eps[s]),
            }
            self.rows.append(row)
            self.row_slot.append(s)
            if self.recorders[s] is not None:
                self.recorders[s].on_step(row, o)
        spent = LOOP_TIME_S
        spent["act"] += t1 - t0
        spent["plant"] += t2 - t1
        spent["learn"] += t3 - t2
        spent["log"] += clock() - t3
        return error, rewards, terminated, truncated

    def end_episode(self, s: int, episode: int, stats: EpisodeStats, terminated: bool) -> None:
        row = stats.row(s, self.seed_ids[s], episode, terminated, self.plants[s].dt_s)
        self.episode_rows.append(row)
        self.episode_slot.append(s)
        if self.recorders[s] is not None:
            self.recorders[s].on_episode(row)

    def result(self) -> RunResult:
        return RunResult(pd.DataFrame(self.rows, columns=STEP_COLUMNS),
                         pd.DataFrame(self.episode_rows, columns=EPISODE_COLUMNS),
                         np.array(self.row_slot, dtype=int),
                         np.array(self.episode_slot, dtype=int))


@dataclass
class EpisodeStats:
    """Running statistics of the current episode of each of ``n`` seed slots: one home
    for every per-episode column of :data:`EPISODE_COLUMNS` (add a metric here only).

    ``update`` once per control step of slot ``s``; ``row`` when its episode ends (then
    ``reset``). ``mean_error_mm`` averages only the steps updated with ``counted=True``
    (a trajectory's track phase, not its lead-in).
    """

    n: int

    def __post_init__(self) -> None:
        n = self.n
        self.steps, self.err_n = np.zeros(n, int), np.zeros(n, int)
        self.err_sum, self.final = np.zeros(n), np.full(n, np.nan)
        self.reward = np.zeros((n, 2))
        self.tail = np.full((n, TAIL_STEPS), np.nan)  # the last TAIL_STEPS errors, a ring
        self.wall = np.full(n, time.perf_counter())

    def update(self, s: int, error_mm: float, rewards, counted: bool = True) -> None:
        self.steps[s] += 1
        if counted:
            self.err_sum[s] += error_mm
            self.err_n[s] += 1
        self.final[s] = error_mm
        self.tail[s, self.steps[s] % TAIL_STEPS] = error_mm
        self.reward[s] += rewards

    def row(self, s: int, seed: int, episode: int, terminated: bool, dt_s: float) -> dict:
        """The episode row of slot ``s`` (:data:`EPISODE_COLUMNS`)."""
        steps = int(self.steps[s])
        return {"seed": seed, "episode": int(episode), "steps": steps,
                "final_error_mm": float(self.final[s]),
                "tail_error_mm": float(np.nanmean(self.tail[s])),
                "mean_error_mm": float(self.err_sum[s] / max(self.err_n[s], 1)),
                "reward_pitch": float(self.reward[s, 0]),
                "reward_yaw": float(self.reward[s, 1]), "terminated": bool(terminated),
                "wall_s": time.perf_counter() - self.wall[s], "sim_s": steps * dt_s}

    def reset(self, s: int) -> None:
        self.steps[s] = self.err_n[s] = 0
        self.err_sum[s], self.final[s], self.reward[s] = 0.0, np.nan, 0.0
        self.tail[s] = np.nan
        self.wall[s] = time.perf_counter()


