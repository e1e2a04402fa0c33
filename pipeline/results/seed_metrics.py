"""Per-seed metrics and frame selection on summary frames (what tables and figures share).

A metric here maps a summary frame (steps or episodes) to one value per seed, indexed by
seed; the claims and the reproduced-vs-reported rows (``pipeline.results.paper``) and the figures
aggregate them over seeds.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from madqn.metrics import rms

# Thresholds of the claims: definitions, not results.
SUCCESS_BELOW_MM = 0.35  # point-tracking success (paper, Section IV-D); also "converged"
ROLLING_EPISODES = 10  # window of the rolling episode error
# the per-episode error (pipeline.results.stage_frames.with_episode_error): the mean of the
# episode's last 10 steps, which where a dithering cycle stops cannot flip (docs/readings.md item 4)
EPISODE_ERROR = "episode_error_mm"
CONVERGE_BY_EPISODE = 100  # the paper's training budget (Section IV-B)
SUBMILLIMETRE_MM = 1.0
RMS_FACTOR = 2.0  # a reproduced RMS counts as reproduced within this factor


# ---------------------------------------------------------------- frame selection
def select(frame: pd.DataFrame, condition: str) -> pd.DataFrame:
    """Rows of one condition."""
    return frame[frame["condition"] == condition]


def track(steps: pd.DataFrame) -> pd.DataFrame:
    """The tracked path: rows with phase ``track``."""
    return steps[steps["phase"] == "track"]


# ---------------------------------------------------------------- per-seed metrics
def track_rms_per_seed(steps: pd.DataFrame) -> pd.Series:
    """RMS of ``error_mm`` over the tracked path, per seed."""
    return track(steps).groupby("seed")["error_mm"].apply(rms)


def track_max_per_seed(steps: pd.DataFrame) -> pd.Series:
    """Max of ``error_mm`` over the tracked path, per seed."""
    return track(steps).groupby("seed")["error_mm"].max()


def point_rms_per_seed(episodes: pd.DataFrame) -> pd.Series:
    """RMS over episodes of each episode's error (``EPISODE_ERROR``), per seed."""
    return episodes.groupby("seed")[EPISODE_ERROR].apply(rms)


def point_max_per_seed(episodes: pd.DataFrame) -> pd.Series:
    """Max over episodes of the episode error, per seed."""
    return episodes.groupby("seed")[EPISODE_ERROR].max()


def episode_window(episodes: pd.DataFrame, first: int, last: int) -> pd.DataFrame:
    """Episodes ``first..last`` counted 1-based (the frames count from 0)."""
    return episodes[(episodes["episode"] >= first - 1) & (episodes["episode"] <= last - 1)]


def rolling_episode_error(episodes: pd.DataFrame, window: int = ROLLING_EPISODES) -> pd.DataFrame:
    """Per seed and episode, the mean episode error of the last ``window`` episodes.

    Columns ``seed, episode, rolling_mm``; the first ``window - 1`` episodes of a seed have
    a shorter window (``min_periods=1``) so curves start at episode 1.
    """
    ordered = episodes.sort_values(["seed", "episode"])
    rolled = ordered.groupby("seed")[EPISODE_ERROR].transform(
        lambda s: s.rolling(window, min_periods=1).mean())
    return ordered[["seed", "episode"]].assign(rolling_mm=rolled.to_numpy())


def converged_episode_per_seed(episodes: pd.DataFrame,
                               below_mm: float = SUCCESS_BELOW_MM) -> pd.Series:
    """First 1-based episode from which a full 10-episode rolling mean of the episode
    error stays below ``below_mm`` through the last episode, per seed (NaN when the last
    is not below it): readings item 13, staying, not a first crossing."""
    out = {}
    for seed, group in episodes.sort_values("episode").groupby("seed"):
        rolled = group[EPISODE_ERROR].rolling(ROLLING_EPISODES).mean().to_numpy()
        above = np.flatnonzero(~(rolled < below_mm))  # NaN (short window) counts as above
        start = 0 if above.size == 0 else above[-1] + 1
        out[seed] = (float(group["episode"].iloc[start] + 1) if start < len(rolled)
                     else float("nan"))
    return pd.Series(out, dtype=float)


def arrived_per_seed(episodes: pd.DataFrame, last: int = ROLLING_EPISODES) -> pd.Series:
    """1.0 where over half of a seed's last ``last`` episodes ended by arrival."""
    tail = episodes.sort_values("episode").groupby("seed").tail(last)
    return (tail.groupby("seed")["terminated"].mean() > 0.5).astype(float)


# -- the return curves of Fig. 4 (readings item 13)
STABLE_BAND = 0.1  # of the trailing mean's range: "stabilized" within this of its end level


def trailing_returns(episodes: pd.DataFrame) -> dict[int, np.ndarray]:
    """Per seed, ``(returns, T)``: the summed return of each episode (``reward_pitch +
    reward_yaw``) and its 10-episode trailing mean from episode 10 on, both aligned."""
    out = {}
    for seed, group in episodes.sort_values("episode").groupby("seed"):
        ret = (group["reward_pitch"] + group["reward_yaw"]).to_numpy(dtype=float)
        trail = pd.Series(ret).rolling(ROLLING_EPISODES).mean().to_numpy()
        out[seed] = np.stack([ret, trail])[:, ROLLING_EPISODES - 1:]
    return out


def stable_episode_per_seed(episodes: pd.DataFrame, band: float = STABLE_BAND) -> pd.Series:
    """First 1-based episode ``e >= 10`` after which the trailing mean return stays within
    ``band`` x its range of its final level, per seed (NaN under 10 episodes)."""
    out = {}
    for seed, (_, trail) in trailing_returns(episodes).items():
        if trail.size == 0:
            out[seed] = float("nan")
            continue
        width = band * (trail.max() - trail.min())
        outside = np.flatnonzero(np.abs(trail - trail[-1]) > width)
        first = 0 if outside.size == 0 else outside[-1] + 1
        out[seed] = float(first + ROLLING_EPISODES)
    return pd.Series(out, dtype=float)


def final_return_per_seed(episodes: pd.DataFrame) -> pd.Series:
    """The trailing mean return at the last episode (``L`` of readings item 13)."""
    return pd.Series({s: float(t[-1]) if t.size else float("nan")
                      for s, (_, t) in trailing_returns(episodes).items()}, dtype=float)


def return_spread_per_seed(episodes: pd.DataFrame) -> pd.Series:
    """The standard deviation of the return about its trailing mean, per seed."""
    return pd.Series({s: float(np.std(r - t, ddof=1)) if r.size > 1 else float("nan")
                      for s, (r, t) in trailing_returns(episodes).items()}, dtype=float)


def converged_per_seed(episodes: pd.DataFrame, by_episode: int = CONVERGE_BY_EPISODE,
                       below_mm: float = SUCCESS_BELOW_MM) -> pd.Series:
    """1.0 where a seed converged (under ``below_mm``) at or before ``by_episode``."""
    first = converged_episode_per_seed(episodes, below_mm)
    return (first <= by_episode).astype(float)


def total_steps_per_seed(episodes: pd.DataFrame,
                         n_episodes: int = CONVERGE_BY_EPISODE) -> pd.Series:
    """Total control steps over the first ``n_episodes`` episodes, per seed."""
    return episode_window(episodes, 1, n_episodes).groupby("seed")["steps"].sum().astype(float)


def control_minutes_per_seed(episodes: pd.DataFrame,
                             n_episodes: int = CONVERGE_BY_EPISODE) -> pd.Series:
    """Control time of the first ``n_episodes`` episodes in minutes: their steps at the
    control rate (50 ms each at 20 Hz), what they would take on a robot at that rate."""
    return episode_window(episodes, 1, n_episodes).groupby("seed")["sim_s"].sum() / 60.0


def compute_minutes_per_seed(episodes: pd.DataFrame,
                             n_episodes: int = CONVERGE_BY_EPISODE) -> pd.Series:
    """Measured compute (wall clock of the loop) of the first ``n_episodes`` episodes, min."""
    return episode_window(episodes, 1, n_episodes).groupby("seed")["wall_s"].sum() / 60.0


def window_max_per_seed(steps: pd.DataFrame, start_s: float, duration_s: float) -> pd.Series:
    """Max error in the time window ``[start_s, start_s + duration_s]``, per seed."""
    inside = steps[(steps["t_s"] >= start_s) & (steps["t_s"] <= start_s + duration_s)]
    return inside.groupby("seed")["error_mm"].max()


def paired_ratio(numerator: pd.Series, denominator: pd.Series) -> pd.Series:
    """Per-seed ratio over the seeds both series have."""
    seeds = numerator.index.intersection(denominator.index)
    return numerator[seeds] / denominator[seeds]


def reduction_pct(before: pd.Series, after: pd.Series) -> pd.Series:
    """Per-seed reduction ``100 (before - after) / before`` over shared seeds."""
    return 100.0 * (1.0 - paired_ratio(after, before))


def window_rms_per_seed(steps: pd.DataFrame, start_s: float, duration_s: float) -> pd.Series:
    """RMS error of the tracked path in ``[start_s, start_s + duration_s]``, per seed."""
    tracked = track(steps)
    inside = tracked[(tracked["t_s"] >= start_s) & (tracked["t_s"] <= start_s + duration_s)]
    return inside.groupby("seed")["error_mm"].apply(rms)


def early_minus_late_per_seed(episodes: pd.DataFrame, n: int) -> pd.Series:
    """Mean episode error of a seed's first ``n`` episodes minus that of its last ``n``
    (positive: the error fell), NaN with fewer than ``2 n`` episodes."""
    out = {}
    for seed, group in episodes.sort_values("episode").groupby("seed"):
        err = group[EPISODE_ERROR].to_numpy(dtype=float)
        out[seed] = float(err[:n].mean() - err[-n:].mean()) if err.size >= 2 * n else np.nan
    return pd.Series(out, dtype=float)


def error_slope_per_seed(episodes: pd.DataFrame) -> pd.Series:
    """Least-squares slope of the episode error against the episode number (mm per
    episode), per seed (NaN with fewer than 2 episodes)."""
    out = {}
    for seed, group in episodes.sort_values("episode").groupby("seed"):
        x = group["episode"].to_numpy(dtype=float)
        y = group[EPISODE_ERROR].to_numpy(dtype=float)
        out[seed] = _slope(x, y) if x.size >= 2 else np.nan
    return pd.Series(out, dtype=float)


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope in closed form from correctly rounded sums (``math.fsum``), so
    the same bits on every host (``np.polyfit`` goes through the host's LAPACK)."""
    xm, ym = math.fsum(x) / x.size, math.fsum(y) / y.size
    dx = x - xm
    return math.fsum(dx * (y - ym)) / math.fsum(dx * dx)


def lead_in_steps_per_seed(steps: pd.DataFrame) -> pd.Series:
    """Steps of the lead-in (it ends at the first step under the arrival threshold)."""
    return (steps["phase"] == "lead_in").groupby(steps["seed"]).sum().astype(float)


def tip_jerk_rms_per_seed(steps: pd.DataFrame) -> pd.Series:
    """RMS over the tracked path of the tip's second difference ``p(t+1) - 2 p(t) +
    p(t-1)`` (mm), the true tip where logged, else the measured one, per seed."""
    out = {}
    for seed, group in track(steps).sort_values("step").groupby("seed"):
        true = group[["true_tip_x_mm", "true_tip_y_mm"]].to_numpy(dtype=float)
        tip = true if np.isfinite(true).all() else group[["tip_x_mm", "tip_y_mm"]].to_numpy(
            dtype=float)
        second = np.diff(tip, n=2, axis=0)
        out[seed] = float(np.sqrt(np.mean(np.sum(second**2, axis=1)))) if len(second) else np.nan
    return pd.Series(out, dtype=float)


# -- convergence by a per-seed margin (readings item 17)
def final_rolling_error_per_seed(episodes: pd.DataFrame) -> pd.Series:
    """The full 10-episode rolling mean of the episode error at a seed's last episode, mm
    (NaN under 10 episodes): under a band exactly when the seed converged (item 13)."""
    out = {}
    for seed, group in episodes.sort_values("episode").groupby("seed"):
        err = group[EPISODE_ERROR].to_numpy(dtype=float)
        out[seed] = float(err[-ROLLING_EPISODES:].mean()) if err.size >= ROLLING_EPISODES \
            else np.nan
    return pd.Series(out, dtype=float)


def arrival_fraction_per_seed(episodes: pd.DataFrame, last: int = ROLLING_EPISODES) -> pd.Series:
    """The fraction of a seed's last ``last`` episodes that ended by arrival."""
    tail = episodes.sort_values("episode").groupby("seed").tail(last)
    return tail.groupby("seed")["terminated"].mean().astype(float)


def censored_convergence_episode_per_seed(episodes: pd.DataFrame,
                                          below_mm: float = SUCCESS_BELOW_MM) -> pd.Series:
    """:func:`converged_episode_per_seed`, a seed that never converges counted at its
    episodes run + 1 (a lower bound on its convergence episode)."""
    first = converged_episode_per_seed(episodes, below_mm)
    runs = episodes.groupby("seed")["episode"].max() + 2.0  # 0-based last episode, + 1
    return first.fillna(runs[first.index])


# -- the success rate of Fig. 8(a) (readings item 18)
def success_rise_per_seed(episodes: pd.DataFrame,
                          threshold_mm: float = SUCCESS_BELOW_MM) -> pd.Series:
    """Fraction of episodes whose episode error is under ``threshold_mm`` over the second
    half of a seed's episodes minus over the first half (NaN under 2 episodes)."""
    out = {}
    for seed, group in episodes.sort_values("episode").groupby("seed"):
        ok = (group[EPISODE_ERROR].to_numpy(dtype=float) < threshold_mm).astype(float)
        half = ok.size // 2
        out[seed] = float(ok[ok.size - half:].mean() - ok[:half].mean()) if half else np.nan
    return pd.Series(out, dtype=float)


# -- the shield's babbling (readings item 18)
def reversals_per_step_per_seed(steps: pd.DataFrame, first_steps: int) -> pd.Series:
    """Sign reversals of the applied cable steps (``a_t a_(t-1) < 0``) on both cables
    over a run's first ``first_steps`` steps, per step pair and cable (0 to 1), per seed."""
    out = {}
    cols = ["action_pitch_mm", "action_yaw_mm"]
    for seed, group in steps.sort_values("step").groupby("seed"):
        a = group[cols].to_numpy(dtype=float)[:first_steps]
        pairs = a[1:] * a[:-1]
        out[seed] = float(np.mean(pairs < 0)) if pairs.size else np.nan
    return pd.Series(out, dtype=float)


# -- the across-seed spread of Fig. 4 (readings item 19)
def returns_by_seed(episodes: pd.DataFrame, reward: str | list[str]) -> pd.DataFrame:
    """Episode x seed table of a return: ``reward`` one column or the sum of several."""
    cols = [reward] if isinstance(reward, str) else list(reward)
    ret = episodes[cols].sum(axis=1)
    return episodes.assign(_ret=ret).pivot_table(index="episode", columns="seed",
                                                 values="_ret")


def mean_across_seed_sd(table: pd.DataFrame) -> float:
    """Across-seed standard deviation (ddof 1) of each episode's return, averaged over
    the episodes (NaN under 2 seeds)."""
    return float(table.std(axis=1, ddof=1).mean()) if table.shape[1] >= 2 else np.nan


def jackknife_per_seed(stat, seeds: list) -> pd.Series:
    """Jackknife pseudo-values ``n m - (n - 1) m_(-s)`` of a statistic ``stat(seeds)``
    over seeds: per-seed values whose mean and t-interval judge a statistic that only
    exists across seeds (NaN under 3 seeds)."""
    n = len(seeds)
    if n < 3:
        return pd.Series({s: np.nan for s in seeds}, dtype=float)
    whole = stat(seeds)
    return pd.Series({s: n * whole - (n - 1) * stat([t for t in seeds if t != s])
                      for s in seeds}, dtype=float)
