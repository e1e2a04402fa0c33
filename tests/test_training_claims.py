"""Training judged as the paper judges it (docs/readings.md item 13), on synthetic curves."""

import numpy as np
import pandas as pd
import pytest

from pipeline.results.seed_metrics import (
    EPISODE_ERROR,
    arrived_per_seed,
    converged_episode_per_seed,
    final_return_per_seed,
    return_spread_per_seed,
    stable_episode_per_seed,
)


def episodes(returns, errors=None, terminated=None, seed=0) -> pd.DataFrame:
    n = len(returns)
    ret = np.asarray(returns, dtype=float)
    return pd.DataFrame({
        "seed": seed, "episode": np.arange(n), "reward_pitch": ret / 2, "reward_yaw": ret / 2,
        EPISODE_ERROR: np.zeros(n) if errors is None else np.asarray(errors, dtype=float),
        "terminated": np.zeros(n, bool) if terminated is None else np.asarray(terminated)})


def ramp_then_flat(stable_at: int, n: int = 100, low=-400.0, high=-50.0) -> np.ndarray:
    """A return rising linearly to ``high`` at episode ``stable_at`` (1-based), flat after."""
    e = np.arange(1, n + 1)
    return np.where(e < stable_at, low + (high - low) * (e - 1) / (stable_at - 1), high)


def test_stabilisation_is_where_the_trailing_mean_settles():
    # the trailing mean of 10 reaches the plateau 9 episodes after the return does; the
    # band (10 % of the trailing range) lets it in about a episode earlier
    got = stable_episode_per_seed(episodes(ramp_then_flat(60))).iloc[0]
    assert 60 <= got <= 69
    later = stable_episode_per_seed(episodes(ramp_then_flat(80))).iloc[0]
    assert later > got + 15


def test_a_late_excursion_resets_stabilisation():
    r = ramp_then_flat(40)
    r[90] = -2000.0  # one bad episode late: the trailing mean leaves the band
    assert stable_episode_per_seed(episodes(r)).iloc[0] >= 91


def test_final_return_and_spread():
    rng = np.random.default_rng(0)
    # flat curves: during a ramp the trailing mean lags, which the spread also counts
    calm = np.full(100, -50.0) + rng.normal(0, 5, 100)
    wild = np.full(100, -120.0) + rng.normal(0, 40, 100)
    assert final_return_per_seed(episodes(calm)).iloc[0] > \
        final_return_per_seed(episodes(wild)).iloc[0]
    assert return_spread_per_seed(episodes(wild)).iloc[0] > \
        3 * return_spread_per_seed(episodes(calm)).iloc[0]


def test_converged_means_staying_under_the_band_not_a_first_crossing():
    err = np.full(100, 0.2)
    assert converged_episode_per_seed(episodes(np.zeros(100), err)).iloc[0] == 10
    err[50:60] = 1.0  # crosses under early, then leaves: converges only after coming back
    first = converged_episode_per_seed(episodes(np.zeros(100), err)).iloc[0]
    assert 60 < first <= 70
    err[-1] = 5.0  # not under the band at the end: not converged
    assert np.isnan(converged_episode_per_seed(episodes(np.zeros(100), err)).iloc[0])


@pytest.mark.parametrize("ends, want", [(6, 1.0), (5, 0.0), (0, 0.0)])
def test_arrival_is_most_of_the_last_ten_episodes(ends, want):
    term = np.zeros(100, bool)
    term[100 - ends:] = True
    assert arrived_per_seed(episodes(np.zeros(100), terminated=term)).iloc[0] == want


def _hw(madqn_tail_mm, dqn_tail_mm, n_episodes: int = 100):
    """hw_train episodes of 5 seeds: each seed's episode error constant at its value."""
    from pipeline.results.stage_frames import Summary

    rows = []
    for controller, tails in (("madqn", madqn_tail_mm), ("dqn", dqn_tail_mm)):
        for seed, tail in enumerate(tails):
            rows += [{"seed": seed, "episode": e, "condition": controller,
                      "episode_error_mm": float(tail), "terminated": tail < 0.35,
                      "steps": 50} for e in range(n_episodes)]
    return {"hw_train": Summary(pd.DataFrame(), pd.DataFrame(rows))}


def test_convergence_margin_decides_at_five_seeds():
    from pipeline.results import claim_training

    good = _hw([0.20, 0.22, 0.25, 0.21, 0.24], [0.60, 0.70, 0.55, 0.80, 0.65])
    out = claim_training.convergence(good, None, "hw_train")
    assert out.judged.verdict == "holds" and out.judged.n == 5
    bad = _hw([0.60, 0.70, 0.55, 0.80, 0.65], [0.60, 0.70, 0.55, 0.80, 0.65])
    assert claim_training.convergence(bad, None, "hw_train").judged.verdict == "contradicted"
    arrive = claim_training.convergence(good, None, "hw_train", by="arrival")
    assert arrive.judged.effect == pytest.approx(0.5)


def test_faster_counts_a_seed_that_never_converges_at_the_episodes_run():
    from pipeline.results import claim_training

    out = claim_training.faster(_hw([0.2] * 5, [0.6] * 5), None, "hw_train")
    assert out.judged.effect == pytest.approx(101 - 10)  # converged at episode 10 (window)
    assert out.judged.verdict == "holds" and out.passed


def test_faster_verdict_follows_which_agent_converges_first():
    """hw_faster's verdict, not only its effect: the single agent converging where MADQN
    does not contradicts; both converging at the same episode cannot hold; the single
    agent failing on some seeds only is inconclusive at 5 seeds."""
    from pipeline.results import claim_training

    slower = claim_training.faster(_hw([0.6] * 5, [0.2] * 5), None, "hw_train").judged
    assert slower.verdict == "contradicted" and slower.effect == pytest.approx(10 - 101)
    tie = claim_training.faster(_hw([0.2] * 5, [0.2] * 5), None, "hw_train").judged
    assert tie.verdict == "inconclusive" and tie.effect == 0
    some = claim_training.faster(_hw([0.2] * 5, [0.2, 0.6, 0.2, 0.6, 0.2]), None, "hw_train")
    assert some.judged.verdict == "inconclusive"
    assert some.judged.effect == pytest.approx(2 * 91 / 5)


def test_return_sd_is_judged_across_seeds_by_the_jackknife():
    from pipeline.results import claim_training
    from pipeline.results.stage_frames import Summary

    rng = np.random.default_rng(0)
    rows = []
    for seed in range(5):
        for e in range(30):
            rows.append({"seed": seed, "episode": e, "condition": "dqn",
                         "reward_pitch": rng.normal(0, 5), "reward_yaw": rng.normal(0, 5)})
            rows.append({"seed": seed, "episode": e, "condition": "madqn",
                         "reward_pitch": rng.normal(0, 1), "reward_yaw": rng.normal(0, 1)})
    frame = pd.DataFrame(rows)
    out = claim_training.return_sd({"sim_train": Summary(pd.DataFrame(), frame)}, None,
                                   "sim_train")
    assert out.judged.verdict == "holds" and len(out.per_seed["margin"]) == 5
    swapped = frame.assign(condition=frame["condition"].map({"dqn": "madqn", "madqn": "dqn"}))
    back = claim_training.return_sd({"sim_train": Summary(pd.DataFrame(), swapped)}, None,
                                    "sim_train")
    assert back.judged.verdict == "contradicted"


def test_rolling_level_and_decrease_at_episode_100():
    """Episode errors falling linearly from 1.0 to 0.25 mm over 100 episodes: the rolling
    mean at 100 is the last 10 episodes' mean, the decrease that at 10 minus it."""
    from pipeline.results import claim_training
    from pipeline.results.stage_frames import Summary

    rows = []
    for seed, end in enumerate((0.24, 0.25, 0.26, 0.25, 0.245)):
        errors = np.linspace(1.0, end, 100)
        rows += [{"seed": seed, "episode": e, "condition": "madqn",
                  "episode_error_mm": float(errors[e])} for e in range(100)]
    summaries = {"hw_train": Summary(pd.DataFrame(), pd.DataFrame(rows))}
    level = claim_training.rolling_level(summaries, None, "hw_train", "madqn", 100,
                                         [0.2, 0.3125])
    want = [float(np.linspace(1.0, end, 100)[90:].mean()) for end in
            (0.24, 0.25, 0.26, 0.25, 0.245)]
    assert level.per_seed["value"].to_numpy() == pytest.approx(want)
    assert level.judged.verdict == "holds"
    drop = claim_training.rolling_decreases(summaries, None, "hw_train", "madqn", 100)
    assert drop.judged.verdict == "holds" and drop.judged.effect > 0.6
    short = claim_training.rolling_level({"hw_train": Summary(pd.DataFrame(), pd.DataFrame(
        [r for r in rows if r["episode"] < 50]))}, None, "hw_train", "madqn", 100, [0.2, 0.3])
    assert short.judged.verdict == "-"  # not run to episode 100: no value
