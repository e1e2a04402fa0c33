"""The measures of the training statements (Section III's Fig. 4, Section IV-B's Fig. 6;
docs/readings.md items 13, 15, 17 and 19): MADQN's arm against the single agent's, per seed."""

from __future__ import annotations

import pandas as pd

from pipeline.results.claim_outcome import (
    Outcome,
    Summaries,
    episodes_of,
    margin_outcome,
    missing,
    relative_outcome,
    within_outcome,
)
from pipeline.results.seed_metrics import (
    EPISODE_ERROR,
    ROLLING_EPISODES,
    STABLE_BAND,
    SUCCESS_BELOW_MM,
    arrival_fraction_per_seed,
    censored_convergence_episode_per_seed,
    compute_minutes_per_seed,
    episode_window,
    final_return_per_seed,
    final_rolling_error_per_seed,
    jackknife_per_seed,
    mean_across_seed_sd,
    paired_ratio,
    return_spread_per_seed,
    returns_by_seed,
    select,
    stable_episode_per_seed,
    total_steps_per_seed,
)
from pipeline.results.verdict import paired_margin

ARMS = ("madqn", "dqn")


def _arms(summaries: Summaries, stage: str, fn) -> dict[str, pd.Series] | None:
    """``fn`` of each controller's episodes per seed, None where a stage or arm is absent."""
    summary = summaries.get(stage)
    if summary is None:
        return None
    out = {c: fn(select(summary.episodes, c)).dropna() for c in ARMS}
    return out if all(len(v) for v in out.values()) else None


def convergence(summaries: Summaries, rows, stage: str, by: str = "error",
                below_mm: float = SUCCESS_BELOW_MM) -> Outcome:
    """MADQN converges, the single agent does not (readings item 17): per seed the smaller
    of MADQN's and the single agent's distance to the band on the right side of it, the
    final rolling error in mm (or the fraction of arrivals against 1/2)."""
    fn = arrival_fraction_per_seed if by == "arrival" else final_rolling_error_per_seed
    arms = _arms(summaries, stage, fn)
    if arms is None:
        return missing(f"{stage}, or {ROLLING_EPISODES} episodes of each arm")
    joined = arms["madqn"].to_frame("m").join(arms["dqn"].to_frame("d"), how="inner")
    if by == "arrival":
        margin = pd.concat([joined["m"] - 0.5, 0.5 - joined["d"]], axis=1).min(axis=1)
        what = "fraction of the last 10 episodes ended by arrival"
    else:
        margin = pd.concat([below_mm - joined["m"], joined["d"] - below_mm], axis=1).min(axis=1)
        what = f"final 10-episode rolling error against {below_mm:g} mm"
    return margin_outcome(f"{what}: madqn {joined['m'].mean():.3g}, dqn "
                          f"{joined['d'].mean():.3g}", margin)


def faster(summaries: Summaries, rows, stage: str,
           below_mm: float = SUCCESS_BELOW_MM) -> Outcome:
    """MADQN converges in fewer episodes: the single agent's convergence episode minus
    MADQN's, a seed that never converges at its episodes run + 1 (readings item 17)."""
    arms = _arms(summaries, stage,
                 lambda eps: censored_convergence_episode_per_seed(eps, below_mm))
    if arms is None:
        return missing(stage)
    return margin_outcome(f"convergence episode (not converged: episodes + 1): madqn "
                          f"{arms['madqn'].mean():.3g}, dqn {arms['dqn'].mean():.3g}",
                          paired_margin(arms["madqn"], arms["dqn"]))


def stable_episode(summaries: Summaries, rows, stage: str, controller: str,
                   band: list[float], stable_band: float = STABLE_BAND) -> Outcome:
    eps = episodes_of(summaries, stage, controller)
    if eps is None:
        return missing(f"{stage} {controller}")
    values = stable_episode_per_seed(eps, stable_band)
    return within_outcome(f"stabilisation episode {values.mean():.3g} (within "
                          f"{stable_band:g} of the range) against {band[0]:g}-{band[1]:g}",
                          values, band)


def _returns(summaries: Summaries, stage: str, fn, what: str, higher: str) -> Outcome:
    """Fig. 4's statements on the summed return (readings item 13): ``higher``'s per-seed
    ``fn`` above the other controller's."""
    arms = _arms(summaries, stage, fn)
    if arms is None:
        return missing(stage)
    lower = "dqn" if higher == "madqn" else "madqn"
    return margin_outcome(f"{what}: madqn {arms['madqn'].mean():.3g}, dqn "
                          f"{arms['dqn'].mean():.3g}", paired_margin(arms[lower], arms[higher]))


def final_return(summaries: Summaries, rows, stage: str) -> Outcome:
    return _returns(summaries, stage, final_return_per_seed, "final trailing return", "madqn")


def return_spread(summaries: Summaries, rows, stage: str) -> Outcome:
    return _returns(summaries, stage, return_spread_per_seed,
                    "spread about the trailing mean", "dqn")


AGENT_REWARDS = ("reward_pitch", "reward_yaw")  # MADQN's agent 1 and agent 2 (Fig. 4)


def return_sd(summaries: Summaries, rows, stage: str) -> Outcome:
    """Fig. 4's shaded standard deviation (readings item 19): the single agent's
    across-seed standard deviation of the return, averaged over the episodes, above each
    MADQN agent's; per-seed values by the jackknife over the seeds both arms have."""
    summary = summaries.get(stage)
    if summary is None:
        return missing(stage)
    single = returns_by_seed(select(summary.episodes, "dqn"), list(AGENT_REWARDS))
    agents = [returns_by_seed(select(summary.episodes, "madqn"), r) for r in AGENT_REWARDS]
    seeds = sorted(set(single.columns).intersection(*(a.columns for a in agents)))
    if len(seeds) < 2:
        return missing(f"two seeds of both arms of {stage}")

    def sd_margin(kept: list) -> float:
        return mean_across_seed_sd(single[kept]) - max(mean_across_seed_sd(a[kept])
                                                       for a in agents)

    sds = [mean_across_seed_sd(t[seeds]) for t in (single, *agents)]
    return margin_outcome(f"across-seed SD of the return: single {sds[0]:.3g}, MADQN agents "
                          f"{sds[1]:.3g} and {sds[2]:.3g} (per seed by the jackknife)",
                          jackknife_per_seed(sd_margin, seeds))


_COST = {"steps": (total_steps_per_seed, "total steps over the first 100 episodes", ".0f"),
         "compute": (compute_minutes_per_seed, "measured compute, min", ".2f")}


def fewer_steps(summaries: Summaries, rows, stage: str, unit: str) -> Outcome:
    fn, what, f = _COST[unit]
    arms = _arms(summaries, stage, fn)
    if arms is None:
        return missing(stage)
    return relative_outcome(f"{what}: madqn {arms['madqn'].mean():{f}}, dqn "
                            f"{arms['dqn'].mean():{f}}", arms["madqn"], arms["dqn"])


def time_ratio(summaries: Summaries, rows, stage: str, unit: str, band: list[float]) -> Outcome:
    fn, what, _ = _COST[unit]
    arms = _arms(summaries, stage, fn)
    if arms is None:
        return missing(stage)
    ratio = paired_ratio(arms["dqn"], arms["madqn"])
    return within_outcome(f"single / MADQN ({what}): {ratio.mean():.3g} against "
                          f"{band[0]:g}-{band[1]:g}", ratio, band)


def _rolling_at(eps: pd.DataFrame, episode: int) -> pd.Series:
    """Per seed the mean episode error over episodes ``episode - 9 .. episode`` (1-based;
    NaN where a seed has not run them all)."""
    window = episode_window(eps, episode - ROLLING_EPISODES + 1, episode)
    counts = window.groupby("seed")[EPISODE_ERROR].count()
    return window.groupby("seed")[EPISODE_ERROR].mean().where(counts == ROLLING_EPISODES)


def rolling_level(summaries: Summaries, rows, stage: str, controller: str, episode: int,
                  band: list[float]) -> Outcome:
    """The 10-episode rolling error at ``episode`` within ``band`` mm (readings item 15)."""
    eps = episodes_of(summaries, stage, controller)
    if eps is None:
        return missing(f"{stage} {controller}")
    level = _rolling_at(eps, episode).dropna()
    if level.empty:
        return missing(f"{episode} episodes of {controller}")
    return within_outcome(f"rolling error at episode {episode} {level.mean():.3g} mm against "
                          f"{band[0]:g}-{band[1]:g}", level, band)


def rolling_decreases(summaries: Summaries, rows, stage: str, controller: str,
                      episode: int) -> Outcome:
    """The rolling error at episode 10 (the first full window) minus at ``episode``."""
    eps = episodes_of(summaries, stage, controller)
    if eps is None:
        return missing(f"{stage} {controller}")
    first, last = _rolling_at(eps, ROLLING_EPISODES), _rolling_at(eps, episode)
    drop = (first - last).dropna()
    if drop.empty:
        return missing(f"{episode} episodes of {controller}")
    return margin_outcome(f"rolling error at episode {ROLLING_EPISODES} {first.mean():.3g} mm, "
                          f"at {episode} {last.mean():.3g} mm", drop)
