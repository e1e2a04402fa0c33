"""The control loop: S plants and one S-seed controller in lockstep, seeds independent.

Per control step, for every active seed: ``delta = target - measured tip`` (x, y);
the controller acts; :func:`madqn.step.control_step` (shared with the envs) shields a
discrete controller's indices (Algorithm 2; KMOC is unshielded), steps the plant and
computes the per-agent rewards (Eqs. 1-2) on the same target; with ``learn=True`` the
transition is stored and one learning step runs (online learning, as in the paper's tests).

Step rows: ``delta_*`` is the error the controller saw, ``tip_*`` and ``error_mm`` are
after the step (``error_mm`` from the measured tip, as the paper measures it),
``chosen_*`` is the unshielded action, ``action_*`` what was sent, ``epsilon`` the
exploration rate used for the step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from madqn.agents.base import Controller
from madqn.checkpoint import Checkpoints, resume_run, run_state
from madqn.loop import (
    EPISODE_COLUMNS,
    LOOP_TIME_S,
    STEP_COLUMNS,
    TAIL_STEPS,
    ControlLoop,
    EpisodeStats,
    Recorder,
    RunResult,
    progress_bar,
    reset_loop_time,
)
from madqn.plant import Plant
from madqn.shield import OFF, ShieldConfig
from madqn.task import ARRIVAL_MM, MAX_STEPS, Termination

# the loop's rows and statistics are madqn.loop's; importable from here as before
__all__ = ["EPISODE_COLUMNS", "LOOP_TIME_S", "STACK_SLOTS", "STEP_COLUMNS", "TAIL_STEPS",
           "Condition", "EpisodeStats", "Recorder", "RunResult", "reset_loop_time",
           "run_episodes", "run_stacked", "run_trajectory", "train"]

# seed slots per stacked pass of run_stacked (pipeline key stack_slots): 12 (24 MADQN
# learners) ran fastest of 6, 12 and 18 in benchmarks/stack_speed.py; wider passes spill
# the per-core cache and the rate per learner falls again
STACK_SLOTS = 12


def run_episodes(plants: Sequence[Plant], controller: Controller, target_mm,
                 n_episodes: int, shield: ShieldConfig | Sequence[ShieldConfig] = OFF,
                 learn: bool = True, explore: bool = True,
                 recorder: Recorder | Sequence[Recorder | None] | None = None,
                 max_steps: int = MAX_STEPS, progress: bool | None = None,
                 seeds: Sequence[int] | None = None, episode_offset: int = 0,
                 termination: str = "counted", checkpoints: Checkpoints | None = None
                 ) -> RunResult:
    """Point-reaching episodes to ``target_mm`` ((2,) or per seed (S, 2)), mm.

    Plants are reset once (``seeds``, default the controller's seeds) and sent home
    after every episode. An episode ends on arrival held (terminated, no bootstrap;
    ``termination`` is the :class:`madqn.task.Termination` reading) or after
    ``max_steps`` (truncated). A seed that has run ``n_episodes`` idles. ``shield`` and
    ``recorder``: one for every seed slot, or a sequence with one per slot.

    ``checkpoints`` (one seed slot only: a robot): the run's state is saved after every
    finished episode and, if one was saved, the run goes on from it (the earlier rows are
    recorded again); see :mod:`madqn.checkpoint`.
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    loop = ControlLoop(plants, controller, shield, learn, explore, recorder, seeds)
    n = len(loop.plants)
    target = np.broadcast_to(np.asarray(target_mm, dtype=float), (n, 2)).copy()
    term = Termination(n=n, max_steps=max_steps, mode=termination)
    done_eps, step_no = np.zeros(n, int), np.zeros(n, int)
    if checkpoints is not None:
        done_eps[:] = resume_run(checkpoints, loop)
    active, stats = done_eps < n_episodes, EpisodeStats(n)
    for s in np.flatnonzero(~active):
        loop.plants[s].hold()  # resumed after its last episode: nothing left to command
    with progress_bar(progress, n * n_episodes, f"{controller.kind} episodes") as advance:
        while active.any():
            error, rewards, terminated, truncated = loop.step(
                target, active, term.update, done_eps + episode_offset, step_no, ["point"] * n)
            for s in np.flatnonzero(active):
                stats.update(s, error[s], rewards[s])
            step_no[active] += 1
            ended = active & (terminated | truncated)
            for s in np.flatnonzero(ended):
                loop.end_episode(s, done_eps[s] + episode_offset, stats, terminated[s])
                loop.obs[s] = loop.plants[s].home()
                stats.reset(s)
                done_eps[s] += 1
                step_no[s] = 0
                active[s] = done_eps[s] < n_episodes
                if not active[s]:
                    loop.plants[s].hold()  # its run is over: nothing commands it from here
                if checkpoints is not None:
                    checkpoints.save(run_state(loop, int(done_eps[s])))
                advance()
            term.reset(ended)
    return loop.result()


def _paths(path_mm, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-slot paths padded with their last sample ``(n, T_max, 2)``, and lengths ``(n,)``."""
    per_slot = isinstance(path_mm, (list, tuple)) and len(path_mm) and np.ndim(path_mm[0]) == 2
    paths = [np.asarray(p, dtype=float) for p in (path_mm if per_slot else [path_mm] * n)]
    if len(paths) != n:
        raise ValueError(f"{len(paths)} paths for {n} plants")
    for path in paths:
        if (path.ndim != 2 or path.shape[1] != 2 or len(path) == 0
                or not np.all(np.isfinite(path))):
            raise ValueError(f"path_mm must be a finite (T, 2) array, got shape {path.shape}")
    lengths = np.array([len(p) for p in paths])
    padded = np.stack([np.concatenate([p, np.repeat(p[-1:], lengths.max() - len(p), 0)])
                       for p in paths])
    return padded, lengths


def run_trajectory(plants: Sequence[Plant], controller: Controller, path_mm,
                   shield: ShieldConfig | Sequence[ShieldConfig] = OFF, learn: bool = True,
                   explore: bool = True,
                   recorder: Recorder | Sequence[Recorder | None] | None = None,
                   lead_in_steps: int = 200, progress: bool | None = None,
                   seeds: Sequence[int] | None = None) -> RunResult:
    """Track ``path_mm`` (T, 2), one sample per step, as one continuous episode 0.

    A lead-in (phase ``"lead_in"``) first reaches ``path_mm[0]``, for up to
    ``lead_in_steps`` steps, ending early once the error is under the arrival threshold;
    then phase ``"track"`` follows the path. No termination; ``mean_error_mm`` of the
    episode row is over the track phase only. ``path_mm`` may also be a list of one
    ``(T_s, 2)`` path per seed slot; ``shield`` and ``recorder`` one per slot likewise.
    """
    if lead_in_steps < 0:
        raise ValueError("lead_in_steps must be >= 0")
    n = len(plants)
    paths, lengths = _paths(path_mm, n)
    loop = ControlLoop(plants, controller, shield, learn, explore, recorder, seeds)
    slots = np.arange(n)
    lead_left = np.full(n, int(lead_in_steps))
    k_track, step_no = np.zeros(n, int), np.zeros(n, int)
    active, stats = np.ones(n, bool), EpisodeStats(n)
    never = np.zeros(n, bool)

    def no_termination(error):
        return never, never

    with progress_bar(progress, int(lengths.sum()), "trajectory steps") as advance:
        while active.any():
            leading = lead_left > 0
            target = paths[slots, np.where(leading, 0, np.minimum(k_track, lengths - 1))]
            phase = ["lead_in" if lead else "track" for lead in leading]
            error, rewards, _, _ = loop.step(target, active, no_termination,
                                             np.zeros(n, int), step_no, phase)
            for s in np.flatnonzero(active):
                stats.update(s, error[s], rewards[s], counted=not leading[s])
                if leading[s]:
                    lead_left[s] = 0 if error[s] < ARRIVAL_MM else lead_left[s] - 1
                else:
                    k_track[s] += 1
                    advance()
            step_no[active] += 1
            finished = active & (k_track >= lengths)
            for s in np.flatnonzero(finished):
                loop.plants[s].hold()  # its run is over: nothing commands it from here
                loop.end_episode(s, 0, stats, False)
            active &= ~finished
    return loop.result()


def train(controller: Controller, plants: Sequence[Plant], target_mm, n_episodes: int,
          shield: ShieldConfig = OFF, progress: bool | None = None,
          recorder: Recorder | None = None, seeds: Sequence[int] | None = None,
          termination: str = "counted", checkpoints: Checkpoints | None = None) -> RunResult:
    """Train with exploration and one learning step per control step (Algorithm 1);
    ``checkpoints``: resume and checkpoint at every finished episode (:func:`run_episodes`)."""
    return run_episodes(plants, controller, target_mm, n_episodes, shield=shield, learn=True,
                        explore=True, recorder=recorder, progress=progress, seeds=seeds,
                        termination=termination, checkpoints=checkpoints)


@dataclass
class Condition:
    """One condition of an experiment for :func:`run_stacked`.

    goal_mm: the target (2,) for :func:`run_episodes`, the path (T, 2) for
    :func:`run_trajectory`. seeds: the plants' reset seeds (default the controller's).
    """

    plants: Sequence[Plant]
    controller: Controller
    goal_mm: np.ndarray
    shield: ShieldConfig = OFF
    recorder: Recorder | None = None
    seeds: Sequence[int] | None = None


def run_stacked(run: Callable[..., RunResult], conditions: Sequence[Condition],
                max_slots: int | None = None, **common) -> list[RunResult]:
    """Run independent conditions as batched passes of ``run`` (:func:`run_episodes` or
    :func:`run_trajectory`, with the keywords ``common`` shares); one result per condition,
    in the order given.

    Conditions whose controllers share a kind and config (:meth:`Controller.stack_key`)
    are stacked into one controller (:meth:`Controller.stack`), at most ``max_slots``
    seed slots a pass (None: each condition alone), so each control step is one batched
    act and learning step of every learner, one shield call per config and one plant
    step per slot. Every condition gets exactly what it gets alone (its rows in the same
    order; only the measured ``wall_s`` differs).
    """
    buckets: dict[tuple, list[list[int]]] = {}
    for i, c in enumerate(conditions):
        chunks = buckets.setdefault(c.controller.stack_key(), [])
        size = sum(len(conditions[j].plants) for j in chunks[-1]) if chunks else 0
        if chunks and max_slots is not None and size + len(c.plants) <= max_slots:
            chunks[-1].append(i)
        else:
            chunks.append([i])
    out: list[RunResult | None] = [None] * len(conditions)
    for chunk in sorted((ch for chunks in buckets.values() for ch in chunks),
                        key=lambda ch: ch[0]):
        group = [conditions[i] for i in chunk]

        def per_slot(what, group=group):
            return [what(c) for c in group for _ in c.plants]
        ctrl = (group[0].controller if len(group) == 1
                else Controller.stack([c.controller for c in group]))
        seeds = [s for c in group
                 for s in (c.controller.seeds if c.seeds is None else c.seeds)]
        result = run([p for c in group for p in c.plants], ctrl,
                     per_slot(lambda c: np.asarray(c.goal_mm, dtype=float)),
                     shield=per_slot(lambda c: c.shield),
                     recorder=per_slot(lambda c: c.recorder), seeds=seeds, **common)
        for i, res in zip(chunk, result.split([len(c.plants) for c in group]), strict=True):
            out[i] = res
    return out
