"""The paper's numbers: reproduced-vs-reported rows from the per-seed metrics of
``pipeline.results.seed_metrics`` (the claims: :mod:`pipeline.results.claims`).

Every metric is computed per seed, then reported as the mean over seeds with a 95 %
percentile bootstrap confidence interval over seeds (``madqn.metrics.bootstrap_ci``).
Reported values come only from ``data/paper/reported.yaml``; reproduced values only from
the frames.
"""

from __future__ import annotations

import fnmatch
import logging
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from madqn.metrics import bootstrap_ci
from pipeline.results.seed_metrics import (
    CONVERGE_BY_EPISODE,
    EPISODE_ERROR,
    ROLLING_EPISODES,
    control_minutes_per_seed,
    converged_per_seed,
    episode_window,
    paired_ratio,
    point_max_per_seed,
    point_rms_per_seed,
    reduction_pct,
    select,
    stable_episode_per_seed,
    total_steps_per_seed,
    track_max_per_seed,
    track_rms_per_seed,
    window_max_per_seed,
)
from pipeline.results.stage_frames import Summary
from pipeline.results.verdict import NO_VERDICT, RatioVerdict, judge_ratio

log = logging.getLogger(__name__)

# the repository's data files, independent of the working directory
DATA_DIR = Path(__file__).resolve().parents[2] / "data" / "paper"
REPORTED_PATH = DATA_DIR / "reported.yaml"
DEVIATIONS_PATH = DATA_DIR / "deviations.yaml"

ROW_COLUMNS = ["experiment", "condition", "metric", "reported", "reproduced", "ci_low",
               "ci_high", "n_seeds", "ratio", "ratio_low", "ratio_high", "verdict",
               "reported_in_pi", "deviation"]

# rows that keep their ratio but take no verdict (docs/readings.md items 10 and 17): a
# maximum whose duration is assumed; minutes of control steps, and their ratio, against the
# robot's wall clock (at most a ninth of which the control steps can fill)
NO_VERDICT_ROWS = {("trajectory", "max"): "duration assumed",
                   ("hw_train", "control_time_min"): "not comparable",
                   ("hw_train", "train_time_ratio"): "not comparable"}


# ---------------------------------------------------------------- inputs
def load_reported(path: str | Path = REPORTED_PATH) -> dict:
    """The paper's numbers (``data/paper/reported.yaml``)."""
    with open(path) as fh:
        return yaml.safe_load(fh)


def load_deviations(path: str | Path = DEVIATIONS_PATH) -> list[dict]:
    """Numbers that honestly do not reproduce: ``[{experiment, condition, metric,
    reason}]``. A missing file means none."""
    path = Path(path)
    if not path.exists():
        return []
    with open(path) as fh:
        return yaml.safe_load(fh) or []


def deviation_reason(deviations: list[dict], experiment: str, condition: str, metric: str) -> str:
    """The reason of the first deviation matching the row ('' if none); fields are
    shell-style patterns (``point/*``), and a missing field matches anything."""
    for dev in deviations:
        if "claim" in dev:  # a claim's deviation, not a number's
            continue
        keys = {"experiment": experiment, "condition": condition, "metric": metric}
        if all(fnmatch.fnmatchcase(v, str(dev.get(k, "*"))) for k, v in keys.items()):
            return str(dev.get("reason", "deviation"))
    return ""


# ---------------------------------------------------------------- reproduced rows
PerSeed = Callable[[Summary], pd.Series]


@dataclass(frozen=True)
class Spec:
    """One reported number and how to compute it per seed from its stage's summary."""

    experiment: str
    condition: str
    metric: str
    reported: float
    per_seed: PerSeed


def _steps_metric(condition: str, fn: Callable[[pd.DataFrame], pd.Series]) -> PerSeed:
    return lambda s: fn(select(s.steps, condition))


def _episodes_metric(condition: str, fn: Callable[[pd.DataFrame], pd.Series]) -> PerSeed:
    return lambda s: fn(select(s.episodes, condition))


def _training_specs(reported: Mapping) -> Iterator[Spec]:
    sim = reported.get("sim_train", {})
    if "madqn_stable_episodes" in sim:  # a range: compare with its midpoint
        yield Spec("sim_train", "madqn", "stable_episode",
                   float(np.mean(sim["madqn_stable_episodes"])),
                   _episodes_metric("madqn", stable_episode_per_seed))
    if "single_dqn_converged_by_episode_100" in sim:
        yield Spec("sim_train", "dqn", "converged_within_100",
                   float(sim["single_dqn_converged_by_episode_100"]),
                   _episodes_metric("dqn", converged_per_seed))
    hw = reported.get("hw_train", {})
    for n, value in hw.get("madqn_rms_after_episodes", {}).items():
        yield Spec("hw_train", "madqn", f"rms_after_{n}", float(value), _episodes_metric(
            "madqn", lambda e, n=int(n): point_rms_per_seed(episode_window(e, n - 24, n))))
    if "madqn_rolling_error_after_100" in hw:
        last = CONVERGE_BY_EPISODE
        yield Spec("hw_train", "madqn", "rolling_error_after_100",
                   float(hw["madqn_rolling_error_after_100"]), _episodes_metric(
                       "madqn", lambda e: episode_window(e, last - ROLLING_EPISODES + 1, last)
                       .groupby("seed")[EPISODE_ERROR].mean()))
    if "single_dqn_converged_within_100" in hw:
        yield Spec("hw_train", "dqn", "converged_within_100",
                   float(hw["single_dqn_converged_within_100"]),
                   _episodes_metric("dqn", converged_per_seed))
    minutes = hw.get("train_time_min", {})
    for key, value in minutes.items():
        controller = "dqn" if key == "single_dqn" else key
        # the paper's minutes are robot wall clock; ours the same steps at 20 Hz
        yield Spec("hw_train", controller, "control_time_min", float(value),
                   _episodes_metric(controller, control_minutes_per_seed))
    if {"single_dqn", "madqn"} <= set(minutes):
        yield Spec("hw_train", "dqn/madqn", "train_time_ratio",
                   minutes["single_dqn"] / minutes["madqn"],
                   lambda s: paired_ratio(total_steps_per_seed(select(s.episodes, "dqn")),
                                          total_steps_per_seed(select(s.episodes, "madqn"))))


def _tracking_specs(reported: Mapping) -> Iterator[Spec]:
    traj = reported.get("trajectory", {})
    for shield in ("shield", "no_shield"):
        for shape, values in traj.get(shield, {}).items():
            cond = f"{shape}/{shield}"
            yield Spec("trajectory", cond, "rms", float(values["rms"]),
                       _steps_metric(cond, track_rms_per_seed))
            yield Spec("trajectory", cond, "max", float(values["max"]),
                       _steps_metric(cond, track_max_per_seed))
    for shape, value in traj.get("rms_reduction_pct", {}).items():
        yield Spec("trajectory", shape, "shield_reduction_pct", float(value), lambda s, c=shape:
                   reduction_pct(track_rms_per_seed(select(s.steps, f"{c}/no_shield")),
                                 track_rms_per_seed(select(s.steps, f"{c}/shield"))))
    pay = reported.get("payload", {})
    for grams, value in pay.get("point_rms", {}).items():
        yield Spec("payload", f"point/{grams}g", "rms", float(value),
                   _episodes_metric(f"point/{grams}g", point_rms_per_seed))
    for stage, table in (("payload", pay.get("trajectory_30g", {})),
                         ("nitinol", {k: reported.get("nitinol", {}).get(k, {})
                                      for k in ("madqn", "kmoc")})):
        for controller, shapes in table.items():
            for shape, value in shapes.items():
                cond = f"{shape}/{controller}"
                yield Spec(stage, cond, "rms", float(value),
                           _steps_metric(cond, track_rms_per_seed))


def _foam_collision_specs(reported: Mapping) -> Iterator[Spec]:
    foam = reported.get("foam", {})
    for target, value in foam.get("shield_point_rms", {}).items():
        cond = f"point/{target}/shield"
        yield Spec("foam", cond, "rms", float(value), _episodes_metric(cond, point_rms_per_seed))
    if "shield_point_max_10_16" in foam:
        cond = "point/10,16/shield"
        yield Spec("foam", cond, "max_final_error", float(foam["shield_point_max_10_16"]),
                   _episodes_metric(cond, point_max_per_seed))
    for line, value in foam.get("shield_line_rms", {}).items():
        cond = f"line/{line}/madqn_shield"
        yield Spec("foam", cond, "rms", float(value), _steps_metric(cond, track_rms_per_seed))
    collision = reported.get("collision", {})
    for i, value in enumerate(collision.get("max_error_during_contact", []), start=1):
        yield Spec("collision", "circle/rod", f"max_error_contact_{i}", float(value),
                   lambda s, i=i: _contact_max(s, i))


def _contact_max(summary: Summary, index: int) -> pd.Series:
    """Per-seed max error during the ``index``-th (1-based) rod contact of the run."""
    start_s, duration_s = summary.meta["rod_contacts_s"][index - 1]
    return window_max_per_seed(select(summary.steps, "circle/rod"), start_s, duration_s)


def specs(reported: Mapping) -> list[Spec]:
    """Every reported result the pipeline reproduces (hyperparameters and scenario
    parameters are inputs and are skipped)."""
    return [*_training_specs(reported), *_tracking_specs(reported),
            *_foam_collision_specs(reported)]


PER_SEED_COLUMNS = ["experiment", "condition", "metric", "reported", "seed", "value"]


def per_seed_values(summaries: Mapping[str, Summary], reported: Mapping) -> pd.DataFrame:
    """The per-seed value behind every reproduced number (:data:`PER_SEED_COLUMNS`), in
    the order of :func:`specs`: what ``figures/per_seed.csv`` holds, and all that
    :func:`rows_from_per_seed` needs."""
    out = []
    for spec in specs(reported):
        summary = summaries.get(spec.experiment)
        if summary is None:
            log.info("no %s summary: skipping %s %s", spec.experiment, spec.condition, spec.metric)
            continue
        try:
            values = spec.per_seed(summary)
        except (KeyError, IndexError) as err:
            log.info("cannot compute %s %s %s: %r", spec.experiment, spec.condition, spec.metric,
                     err)
            continue
        values = values[np.isfinite(values)]
        if values.empty:
            log.info("no data for %s %s %s", spec.experiment, spec.condition, spec.metric)
            continue
        out += [{"experiment": spec.experiment, "condition": spec.condition,
                 "metric": spec.metric, "reported": spec.reported, "seed": int(seed),
                 "value": float(v)} for seed, v in values.items()]
    return pd.DataFrame(out, columns=PER_SEED_COLUMNS)


def rows_from_per_seed(per_seed: pd.DataFrame,
                       deviations: list[dict] | None = None) -> pd.DataFrame:
    """One row per reproduced number from its per-seed values: the seed mean, its
    bootstrap CI, the number of seeds, ``ratio = reproduced / reported`` (NaN for a
    reported 0), the verdict with the t-interval of the ratio and whether the reported
    value lies in one seed's prediction interval (:func:`pipeline.results.verdict.
    judge_ratio`, readings item 11), and the deviation reason ('' unless listed in
    ``deviations``, by default ``data/paper/deviations.yaml``)."""
    deviations = load_deviations() if deviations is None else deviations
    rows = []
    for (experiment, condition, metric), group in per_seed.groupby(
            ["experiment", "condition", "metric"], sort=False):
        values = group["value"].to_numpy(dtype=float)
        reported = float(group["reported"].iloc[0])
        mean = float(values.mean())
        low, high = bootstrap_ci(values)
        judged = judge_ratio(values, reported)
        if (experiment, metric) in NO_VERDICT_ROWS:
            judged = RatioVerdict(NO_VERDICT, math.nan, math.nan, None)
        rows.append({"experiment": experiment, "condition": condition, "metric": metric,
                     "reported": reported, "reproduced": mean, "ci_low": low, "ci_high": high,
                     "n_seeds": int(values.size),
                     "ratio": mean / reported if reported else float("nan"),
                     "ratio_low": judged.ratio_low, "ratio_high": judged.ratio_high,
                     "verdict": judged.verdict, "reported_in_pi": judged.reported_in_pi,
                     "deviation": deviation_reason(deviations, experiment, condition, metric)})
    return pd.DataFrame(rows, columns=ROW_COLUMNS)


def reproduce(summaries: Mapping[str, Summary], reported: Mapping,
              deviations: list[dict] | None = None) -> pd.DataFrame:
    """The rows (:func:`rows_from_per_seed`) of the summaries' per-seed values."""
    return rows_from_per_seed(per_seed_values(summaries, reported), deviations)
