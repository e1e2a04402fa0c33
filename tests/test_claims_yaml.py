"""data/paper/claims.yaml and the measures of readings item 15, pinned on synthetic frames."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from synthetic import synthetic_summaries

from pipeline.results import claim_checks as checks
from pipeline.results import claim_tracking, paper
from pipeline.results import claims as claims_mod
from pipeline.results import seed_metrics as sm
from pipeline.results.stage_frames import Summary
from pipeline.results.verdict import judge_exact, judge_within


@pytest.fixture(scope="module")
def synthetic():
    summaries = synthetic_summaries()
    rows = paper.reproduce(summaries, paper.load_reported())
    return summaries, rows, claims_mod.claims(summaries, rows)


def _words(text: str) -> str:
    """The words of a text, LaTeX commands and punctuation aside, for matching quotes."""
    text = re.sub(r"\\(color|ref|cite|label)\{[^}]*\}", " ", text)
    return " " + " ".join(re.findall(r"[a-z0-9]+", text.lower())) + " "


def test_every_entry_names_its_quote_rule_and_check():
    entries = yaml.safe_load(claims_mod.CLAIMS_PATH.read_text())["claims"]
    ids = [e["id"] for e in entries]
    assert len(ids) == len(set(ids))
    for e in entries:
        assert {"claim", "quote", "section", "figure", "stage", "measure", "rule", "check"} <= \
            set(e), e["id"]
        assert e["check"] in checks.CHECKS or e["check"] == "factor_two"
    statements = claims_mod.load_statements()
    assert len({s.claim for s in statements}) == len(statements)
    assert {s.counted for s in statements} == {"claim", "sensitivity", "summary", "no_verdict"}


# the paper beside the checkout (../shared/paper), or where MADQN_PAPER_TEX points
PAPER_TEX = Path(os.environ.get("MADQN_PAPER_TEX") or claims_mod.DATA_DIR.parents[1].parent
                 / "shared" / "paper" / "seed-paper.tex")


def test_every_quote_is_the_papers_words():
    """Each statement's quote (its parts between " ... ") is in the paper's text. The paper
    lives beside the checkout (../shared/paper, or ``MADQN_PAPER_TEX``), not in it (it is
    not ours to redistribute): without it the check skips and says so in pytest's summary,
    and .ci/run prints where it looked."""
    if not PAPER_TEX.exists():
        pytest.skip(f"the paper is not at {PAPER_TEX} (../shared/paper beside the checkout, "
                    "or MADQN_PAPER_TEX): claims.yaml's quotes are not checked against it")
    tex = _words(PAPER_TEX.read_text())
    entries = yaml.safe_load(claims_mod.CLAIMS_PATH.read_text())["claims"]
    checked = 0
    for e in entries:
        if e.get("counted", "claim") in ("claim", "no_verdict"):  # the paper's words
            for part in e["quote"].split(" ... "):
                assert _words(part) in tex, (e["id"], part)
                checked += 1
    assert checked >= len(entries) - 1


def test_the_table_has_one_row_per_statement_in_order(synthetic):
    _, _, table = synthetic
    expected = []
    for s in claims_mod.load_statements():
        expected += ([s.claim, s.claim + ", listed deviations aside"] if s.check == "factor_two"
                     else [s.claim])
    assert list(table["claim"]) == expected
    assert not table["detail"].str.startswith("not checked").any()
    assert set(table["rule"]) <= set(claims_mod.RULES)
    assert (table["quote"] != "").all() and (table["section"] != "").all()


def test_a_statement_whose_data_is_missing_gets_a_row_that_says_so(synthetic):
    summaries, rows, table = synthetic
    without = {k: v for k, v in summaries.items() if k not in ("shield_sweep", "jacobian")}
    again = claims_mod.claims(without, rows)
    assert list(again["claim"]) == list(table["claim"])
    gone = again[again["stage"].isin(["shield_sweep", "jacobian"])]
    assert len(gone) == 5 and gone["detail"].str.startswith("not checked").all()
    assert not gone["passed"].any() and (gone["verdict"] == "-").all()


def test_within_and_exact_rules():
    assert judge_within(np.array([60.0, 65, 70]), 52, 81).verdict == "holds"
    assert judge_within(np.array([20.0, 25, 30]), 52, 81).verdict == "contradicted"
    assert judge_within(np.array([40.0, 60, 80]), 52, 81).verdict == "inconclusive"
    assert judge_within(np.array([60.0]), 52, 81).verdict == "-"
    assert judge_exact(0.2).verdict == "holds" and judge_exact(-0.1).verdict == "contradicted"
    assert judge_exact(0.2).n == 0 and judge_exact(float("nan")).verdict == "-"


def _episodes(errors: dict[int, list[float]]) -> pd.DataFrame:
    return pd.DataFrame([{"seed": s, "episode": i, sm.EPISODE_ERROR: e}
                         for s, errs in errors.items() for i, e in enumerate(errs)])


def test_online_improvement_and_decline_measures():
    falling = _episodes({s: list(np.linspace(0.5 + 0.1 * s, 0.2, 20)) for s in range(3)})
    drop = sm.early_minus_late_per_seed(falling, 5)
    assert (drop > 0).all()
    assert drop[0] == pytest.approx(np.linspace(0.5, 0.2, 20)[:5].mean()
                                    - np.linspace(0.5, 0.2, 20)[-5:].mean())
    assert sm.error_slope_per_seed(falling)[0] == pytest.approx(-0.3 / 19)
    assert np.isnan(sm.early_minus_late_per_seed(_episodes({0: [0.3] * 8}), 5)[0])
    flat = {"foam": Summary(pd.DataFrame(), falling.assign(condition="c"))}
    assert claim_tracking.declines(flat, None, "foam", "c").judged.verdict == "holds"
    rising = {"foam": Summary(pd.DataFrame(), falling.assign(
        condition="c", **{sm.EPISODE_ERROR: falling[sm.EPISODE_ERROR][::-1].to_numpy()}))}
    assert claim_tracking.declines(rising, None, "foam", "c").judged.verdict == "contradicted"


def _path_steps(seed: int, jitter_mm: float, lead_in: int) -> pd.DataFrame:
    n = 60
    t = np.arange(n)
    x = 10 * np.cos(2 * np.pi * t / n) + jitter_mm * (-1.0) ** t  # a step-to-step wobble
    return pd.DataFrame({"seed": seed, "step": np.arange(lead_in + n),
                         "phase": ["lead_in"] * lead_in + ["track"] * n,
                         "true_tip_x_mm": np.r_[np.zeros(lead_in), x],
                         "true_tip_y_mm": np.r_[np.zeros(lead_in), 10 * np.sin(2 * np.pi * t / n)],
                         "tip_x_mm": 0.0, "tip_y_mm": 0.0})


def test_lead_in_and_oscillation_measures():
    steps = pd.concat([_path_steps(0, 0.0, 7), _path_steps(1, 0.1, 3)])
    assert list(sm.lead_in_steps_per_seed(steps)) == [7.0, 3.0]
    jerk = sm.tip_jerk_rms_per_seed(steps)
    assert jerk[0] == pytest.approx(10 * (2 * np.pi / 60) ** 2, rel=0.01)  # the circle's own
    assert jerk[1] == pytest.approx(np.hypot(0.4, jerk[0]), rel=0.01)  # a 0.1 mm wobble: 4 x


def test_k_tradeoff_holds_on_the_synthetic_sweep_and_fails_reversed(synthetic):
    _, _, table = synthetic
    for text in ("a larger K needs more steps", "a smaller K oscillates more"):
        assert table[table["claim"].str.contains(text)].iloc[0]["verdict"] == "holds"
    s = synthetic_summaries()["shield_sweep"]
    swapped = s.steps.assign(condition=s.steps["condition"].map(
        {"K=1/beta=0.1": "K=4/beta=0.1", "K=4/beta=0.1": "K=1/beta=0.1"}).fillna(
        s.steps["condition"]))
    reversed_ = {"shield_sweep": Summary(swapped, s.episodes)}
    assert checks.k_tradeoff(reversed_, None, 0.1, "arrival").judged.verdict == "contradicted"
    assert checks.k_tradeoff(reversed_, None, 0.1, "oscillation").judged.verdict == \
        "contradicted"


def test_coupling_is_deterministic_and_fails_a_cross_dominated_jacobian():
    def probe(cross: float) -> dict[str, Summary]:
        jac = pd.DataFrame({"payload_g": 0.0, "j_xp": [4.0, 4.0], "j_xq": [0.1, cross],
                            "j_yp": [-0.1, 0.2], "j_yq": [4.0, 4.0]})
        return {"jacobian": Summary(jac, pd.DataFrame())}

    weak = checks.coupling(probe(0.4), None, 0.0)
    assert weak.judged.verdict == "holds" and weak.judged.effect == pytest.approx(0.9)
    assert weak.judged.n == 0 and "no seeds" in weak.detail
    assert checks.coupling(probe(5.0), None, 0.0).judged.verdict == "contradicted"
    assert checks.coupling(probe(0.4), None, 10.0).detail.startswith("not checked")


def test_recovery_after_contact(synthetic):
    summaries, rows, table = synthetic
    assert table[table["claim"] == "tracking recovers after rod contact 1"].iloc[0][
        "verdict"] == "holds"
    collision = summaries["collision"]
    steps = collision.steps.copy()
    steps.loc[(steps.t_s > 200) & (steps.t_s <= 220), "error_mm"] = 2.0  # no recovery
    stuck = {"collision": Summary(steps, collision.episodes, collision.meta)}
    assert claim_tracking.recovers(stuck, rows, 1, 20.0).judged.verdict == "contradicted"
    short = {"collision": Summary(steps[steps.t_s < 210], collision.episodes, collision.meta)}
    assert claim_tracking.recovers(short, rows, 1, 20.0).detail.startswith("not checked")


def test_nitinol_advantage_is_a_ratio_of_ratios(synthetic):
    summaries, rows, _ = synthetic
    out = claim_tracking.larger_advantage(summaries, rows, "circle", "log")
    rep = paper.load_reported()
    nit = np.log(rep["nitinol"]["kmoc"]["circle"] / rep["nitinol"]["madqn"]["circle"])
    nylon = np.log(rep["payload"]["trajectory_30g"]["kmoc"]["circle"]
                   / rep["payload"]["trajectory_30g"]["madqn"]["circle"])
    assert out.judged.effect == pytest.approx(nit - nylon, rel=1e-6)
    levels = {("nitinol", "circle/kmoc"): 0.5}  # KMOC close to MADQN on the tube
    worse = claim_tracking.larger_advantage(synthetic_summaries(levels), rows, "circle", "log")
    assert worse.judged.verdict == "contradicted"


def test_stabilisation_band_and_time_ratio(synthetic):
    _, _, table = synthetic

    def row(text):
        return table[table["claim"].str.startswith(text)].iloc[0]

    stab = row("sim_train: MADQN's return stabilises")
    assert stab["verdict"] == "holds" and stab["effect"] == pytest.approx(65, abs=1)
    third = row("hw_train: MADQN trains in a third of the single agent's time")
    # measured, shown, not judged (readings item 10): in the band, it still takes no verdict
    assert third["verdict"] == "-" and third["effect"] == pytest.approx(200 / 60)
    assert third["counted"] == "no_verdict" and third["passed"]
    compute = row("hw_train: MADQN trains in a third of the single agent's measured compute")
    assert compute["verdict"] == "-" and compute["counted"] == "sensitivity"
    assert row("sim_train: MADQN converges within")["counted"] == "sensitivity"


def test_significantly_is_judged_against_a_tenth_of_the_worse_arm(synthetic):
    _, rows, table = synthetic
    row = table[table["claim"] == "MADQN beats KMOC: nitinol circle"].iloc[0]
    rep = paper.load_reported()["nitinol"]
    assert row["significant"] == "holds"
    assert row["relative_effect"] == pytest.approx(1 - rep["madqn"]["circle"]
                                                   / rep["kmoc"]["circle"], rel=1e-6)
    assert table[table["claim"] == "shielding dampens the circle overshoot"].iloc[0][
        "significant"] == ""  # the statement does not say "significantly"
    close = synthetic_summaries({("nitinol", "circle/kmoc"): 1.05 * rep["madqn"]["circle"]})
    near = claims_mod.claims(close, rows)
    near = near[near["claim"] == "MADQN beats KMOC: nitinol circle"].iloc[0]
    assert near["verdict"] == "holds" and near["significant"] == "contradicted"


def test_every_kmoc_statement_has_a_row_per_reading():
    statements = claims_mod.load_statements()
    kmoc_ids = {s.fields["id"] for s in statements if s.fields["kmoc"]}
    assert kmoc_ids == {"payload_kmoc", "nitinol_kmoc", "nitinol_larger", "foam_line_kmoc"}
    for s in statements:
        if s.counted == "claim" and s.fields["id"] in kmoc_ids:
            readings = {r.fields["kmoc"] for r in statements if r.fields["reading_of"] == s.claim}
            assert set(claims_mod.KMOC_READINGS) <= readings, s.claim


def test_success_rise_and_reversals_per_seed():
    eps = pd.DataFrame({"seed": 0, "episode": range(4), sm.EPISODE_ERROR: [0.5, 0.3, 0.2, 0.1]})
    assert sm.success_rise_per_seed(eps, 0.35)[0] == pytest.approx(0.5)  # 1/2 then 2/2
    steps = pd.DataFrame({"seed": 0, "step": range(5),
                          "action_pitch_mm": [0.1, -0.1, 0.1, 0.1, 0.1],
                          "action_yaw_mm": [0.1, 0.1, 0.1, 0.1, 0.0]})
    # pitch reverses twice in 4 pairs, yaw never (a zero is no reversal): 2 of 8
    assert sm.reversals_per_step_per_seed(steps, 5)[0] == pytest.approx(0.25)
    assert sm.reversals_per_step_per_seed(steps, 2)[0] == pytest.approx(0.5)


def test_submillimetre_takes_each_seeds_largest_condition(synthetic):
    summaries, rows, _ = synthetic
    out = claim_tracking.submillimetre(summaries, rows, 1.0)
    found = {}
    for stage in claim_tracking.SHIELDED_STAGES:
        eps = summaries[stage].episodes
        shielded = eps[(eps["controller"] == "madqn") & eps["shield"].astype(bool)]
        for c in shielded["condition"].unique():
            metric = ("track_rms" if len(sm.track(sm.select(summaries[stage].steps, c)))
                      else "point_rms")
            found[(stage, c)] = claim_tracking.per_seed(summaries, stage, metric, c)
    largest = pd.DataFrame(found).max(axis=1)
    assert out.per_seed["margin"].sort_index().to_numpy() == pytest.approx(
        (1.0 - largest).sort_index().to_numpy())


def test_jackknife_recovers_a_mean():
    values = {0: 1.0, 1: 2.0, 2: 6.0}
    pseudo = sm.jackknife_per_seed(lambda seeds: np.mean([values[s] for s in seeds]), [0, 1, 2])
    assert pseudo.to_numpy() == pytest.approx([1.0, 2.0, 6.0])  # a mean's pseudo-values


def _scale_track(summaries, stage: str, condition: str, seed: int, rms_mm: float) -> None:
    """Scale one seed's tracked errors of one condition so its track RMS is ``rms_mm``."""
    now = claim_tracking.per_seed(summaries, stage, "track_rms", condition)[seed]
    steps = summaries[stage].steps
    at = (steps["condition"] == condition) & (steps["seed"] == seed)
    steps.loc[at, "error_mm"] *= rms_mm / now


def test_submillimetre_where_the_worst_seed_mean_rule_disagrees():
    """Seed 0 fails the circle (1.2 mm), seeds 1 and 2 sit at 0.97 mm on the square: the
    square has the worst seed mean, so the old rule (1 mm minus the worst condition's
    per-seed RMS) passes (margins 0.73, 0.03, 0.03); each seed's own largest RMS fails
    (margins -0.2, 0.03, 0.03, seed mean < 0)."""
    summaries = synthetic_summaries()
    rows = paper.reproduce(summaries, paper.load_reported())
    _scale_track(summaries, "trajectory", "circle/shield", 0, 1.2)
    for seed in (1, 2):
        _scale_track(summaries, "trajectory", "square/shield", seed, 0.97)
    circle = claim_tracking.per_seed(summaries, "trajectory", "track_rms", "circle/shield")
    square = claim_tracking.per_seed(summaries, "trajectory", "track_rms", "square/shield")
    assert square.mean() > circle.mean() and (1.0 - square > 0).all()  # old rule: passes
    out = claim_tracking.submillimetre(summaries, rows, 1.0)
    margin = out.per_seed["margin"].sort_index()
    assert margin.to_numpy() == pytest.approx([-0.2, 0.03, 0.03], abs=1e-9)
    assert not out.passed


def test_babbling_direction_verdict_and_window(synthetic):
    """The shield's babbling statement: the unshielded runs of the synthetic frames reverse
    their cable steps on every step, the shielded never, so the margin (unshielded minus
    shielded reversals per step) is +1 and holds; swapped, it is -1 and contradicted.
    Reversals after the first 40 steps do not count."""
    summaries, _, table = synthetic
    row = table[table["claim"] == "shielding decreases the babbling at the start of the "
                "circle"].iloc[0]
    assert row["verdict"] == "holds" and row["effect"] == pytest.approx(1.0)
    args = {"stage": "trajectory", "first_steps": 40}
    swapped = claim_tracking.babbling(summaries, None, better="circle/no_shield",
                                      worse="circle/shield", **args)
    assert swapped.judged.verdict == "contradicted"
    assert swapped.judged.effect == pytest.approx(-1.0)
    summaries = synthetic_summaries()  # not the module's frames: these are changed
    steps = summaries["trajectory"].steps
    late = (steps["condition"] == "circle/shield") & (steps["step"] >= 40)
    steps.loc[late, "action_pitch_mm"] *= (-1.0) ** steps.loc[late, "step"]
    assert late.any()
    out = claim_tracking.babbling(summaries, None, better="circle/shield",
                                  worse="circle/no_shield", **args)
    assert out.judged.effect == pytest.approx(1.0)  # the late reversals are outside
    whole = claim_tracking.babbling(summaries, None, better="circle/shield",
                                    worse="circle/no_shield", stage="trajectory",
                                    first_steps=10_000)
    assert whole.judged.effect < 1.0


def test_every_path_margin_finds_the_seed_with_a_hole():
    """Seed 0 of the synthetic frames tracks the shielded circle at 10 mm: its ratio to
    the median seed's RMS is over 3, so its margin log 3 - log r is negative; clean, the
    largest ratio is seed 2's 1.05 (the frames' seed factors)."""
    summaries = synthetic_summaries()
    clean = claim_tracking.every_path(summaries, None, 3.0).per_seed["margin"]
    assert clean[2] == pytest.approx(np.log(3.0) - np.log(1.05))  # seed factor 1.05
    assert (clean > np.log(3.0) - np.log(1.05) - 1e-9).all()
    _scale_track(summaries, "trajectory", "circle/shield", 0, 10.0)
    out = claim_tracking.every_path(summaries, None, 3.0)
    median = claim_tracking.per_seed(summaries, "trajectory", "track_rms",
                                     "circle/shield").median()
    assert out.per_seed["margin"][0] == pytest.approx(np.log(3.0) - np.log(10.0 / median))
    assert "seed 0" in out.detail and "trajectory circle/shield" in out.detail


def test_under_load_and_steady_on_hand_made_frames():
    jac = pd.DataFrame({"payload_g": [0.0, 0.0, 0.0, 30.0, 30.0, 30.0],
                        "surface_error_mm": [0.1, -0.2, 0.3, 0.5, -0.6, 0.7],
                        "jacobian_error": [0.2, 0.2, 0.2, 0.1, 0.1, 0.1]})
    summaries = {"jacobian": Summary(jac, pd.DataFrame())}
    deform = checks.under_load(summaries, None, "surface_error_mm", 30)
    assert deform.judged.verdict == "holds" and deform.judged.effect == pytest.approx(0.4)
    worse = checks.under_load(summaries, None, "jacobian_error", 30)
    assert worse.judged.verdict == "contradicted" and worse.judged.effect == pytest.approx(-0.1)
    rows = [{"seed": s, "episode": e, "condition": "point/0,8/shield",
             "episode_error_mm": 0.2 + slope * e} for s, slope in enumerate((0.001, 0.002,
                                                                             0.0015))
            for e in range(20)]
    flat = {"foam": Summary(pd.DataFrame(), pd.DataFrame(rows))}
    out = claim_tracking.steady(flat, None, "foam", "point/0,8/shield", [-0.1, 0.1])
    assert out.per_seed["value"].to_numpy() == pytest.approx([0.019, 0.038, 0.0285])
    assert out.judged.verdict == "holds"
    rising = [dict(r, episode_error_mm=0.2 + 0.02 * r["episode"] + 0.001 * r["seed"])
              for r in rows]
    out = claim_tracking.steady({"foam": Summary(pd.DataFrame(), pd.DataFrame(rising))},
                                None, "foam", "point/0,8/shield", [-0.1, 0.1])
    assert out.judged.verdict == "contradicted"  # 0.38 mm over the 20 repeats
