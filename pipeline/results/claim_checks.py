"""The measures of the claims (data/paper/claims.yaml, docs/readings.md items 12, 13, 15
and 16-19), by name.

A check maps the stage summaries (and the reproduced rows, for the summary claims) and
its ``args`` from claims.yaml to an :class:`Outcome`: the seed-mean check, a detail line,
the verdict over seeds and the per-seed values it rests on (which ``per_seed.csv`` keeps,
so :mod:`pipeline.results.rederive` judges them again without the cache). ``CHECKS``
names them for claims.yaml; the training measures are :mod:`pipeline.results.
claim_training`, the tracking ones :mod:`pipeline.results.claim_tracking`, the rule over
the per-seed values :mod:`pipeline.results.claim_outcome`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from pipeline.results import claim_tracking, claim_training
from pipeline.results.claim_outcome import (
    Outcome,
    Summaries,
    judge_arms,
    margin_outcome,
    missing,
    outcome,
    significance,
)
from pipeline.results.seed_metrics import (
    RMS_FACTOR,
    lead_in_steps_per_seed,
    select,
    tip_jerk_rms_per_seed,
)
from pipeline.results.verdict import paired_margin

__all__ = ["CHECKS", "FACTOR_METRICS", "Outcome", "factor_two", "judge_arms", "significance"]


# ---------------------------------------------------------------- jacobian, shield sweep
def coupling(summaries: Summaries, rows, payload_g: float) -> Outcome:
    summary = summaries.get("jacobian")
    if summary is None:
        return missing("jacobian")
    jac = summary.steps
    if not {"j_xp", "j_xq", "j_yp", "j_yq", "payload_g"} <= set(jac.columns):
        return missing("the jacobian probe's columns")
    jac = jac[jac["payload_g"] == float(payload_g)]
    if jac.empty:
        return missing(f"jacobian at {payload_g:g} g")
    cross = np.maximum((jac["j_xq"] / jac["j_xp"]).abs(), (jac["j_yp"] / jac["j_yq"]).abs())
    worst = float(cross.max())
    return outcome(f"largest cross-coupling over {len(jac)} pulls: {worst:.3g} (median "
                    f"{float(cross.median()):.3g}; deterministic probe, no seeds)",
                    {"deterministic": pd.Series([1.0 - worst], [0])})


def under_load(summaries: Summaries, rows, column: str, payload_g: float) -> Outcome:
    """The Jacobian probe's ``column`` (``surface_error_mm``: the tip off the CC surface;
    ``jacobian_error``: the CC Jacobian's relative error), its median over the probed pulls
    (absolute) at ``payload_g`` minus at 0 g (readings item 15; deterministic)."""
    summary = summaries.get("jacobian")
    if summary is None:
        return missing("jacobian")
    jac = summary.steps
    if not {column, "payload_g"} <= set(jac.columns):
        return missing(f"the jacobian probe's {column}")
    median = {g: float(np.median(np.abs(jac.loc[jac["payload_g"] == g, column])))
              for g in (0.0, float(payload_g)) if (jac["payload_g"] == g).any()}
    if len(median) < 2:
        return missing(f"jacobian at 0 and {payload_g:g} g")
    rise = median[float(payload_g)] - median[0.0]
    return outcome(f"median |{column}| over the pulls: 0 g {median[0.0]:.3g}, {payload_g:g} g "
                   f"{median[float(payload_g)]:.3g} (deterministic probe, no seeds)",
                   {"deterministic": pd.Series([rise], [0])})


def k_tradeoff(summaries: Summaries, rows, beta: float, what: str) -> Outcome:
    summary = summaries.get("shield_sweep")
    if summary is None:
        return missing("shield_sweep")
    eps = summary.episodes
    grid = eps[np.isclose(eps["beta"].astype(float), beta)] if "beta" in eps else eps.iloc[:0]
    ks = sorted(grid["K_mm"].astype(float).unique()) if len(grid) else []
    if len(ks) < 2:
        return missing(f"two values of K at beta {beta:g}")
    steps = {k: select(summary.steps, f"K={k:g}/beta={beta:g}") for k in (ks[0], ks[-1])}
    if what == "arrival":
        small, large = (lead_in_steps_per_seed(steps[k]) for k in (ks[0], ks[-1]))
        return margin_outcome(f"lead-in steps: K={ks[-1]:g} {large.mean():.3g}, K={ks[0]:g} "
                              f"{small.mean():.3g}", paired_margin(small, large))
    small, large = (tip_jerk_rms_per_seed(steps[k]) for k in (ks[0], ks[-1]))
    return margin_outcome(f"tip second-difference RMS: K={ks[0]:g} {small.mean():.3g} mm, "
                          f"K={ks[-1]:g} {large.mean():.3g} mm", paired_margin(large, small))


# ---------------------------------------------------------------- the summary rows
FACTOR_METRICS = r"rms(_after_\d+)?|max(_\w+)?"  # every reported RMS and maximum


def factor_two(rows: pd.DataFrame, aside: bool) -> Outcome:
    """Every reproduced RMS and maximum within ``RMS_FACTOR`` of the reported value (all
    of them, or the listed deviations aside)."""
    measured = rows[rows["metric"].str.fullmatch(FACTOR_METRICS)]
    checked = measured[measured["deviation"] == ""] if aside else measured
    outside = checked[(checked["ratio"] > RMS_FACTOR) | (checked["ratio"] < 1 / RMS_FACTOR)]
    detail = [f"{len(checked)} rows checked (maxima over the paths' assumed durations)"]
    detail += [f"outside: {r.experiment} {r.condition} {r.metric} ratio {r.ratio:.2f}"
               for r in outside.itertuples()]
    if aside:
        detail += [f"aside: {r.experiment} {r.condition} {r.metric}"
                   for r in measured[measured["deviation"] != ""].itertuples()]
    return Outcome(bool(len(checked)) and outside.empty, "; ".join(detail))


CHECKS: dict[str, Callable[..., Outcome]] = {
    f.__name__: f for f in (
        claim_training.convergence, claim_training.faster, claim_training.stable_episode,
        claim_training.final_return, claim_training.return_spread, claim_training.return_sd,
        claim_training.fewer_steps, claim_training.time_ratio, claim_tracking.less,
        claim_tracking.below, claim_tracking.submillimetre, claim_tracking.success_rises,
        claim_tracking.babbling, claim_tracking.improves, claim_tracking.declines,
        claim_tracking.larger_advantage, claim_tracking.contact, claim_tracking.recovers,
        claim_tracking.steady, claim_tracking.smoother, claim_tracking.every_path,
        claim_training.rolling_level, claim_training.rolling_decreases, coupling,
        under_load, k_tradeoff)}
