"""One robot, one run (docs/readings.md item 20): the twin's spread borrowed."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from pipeline.results import claims as claims_mod
from pipeline.results import one_run, paper, rederive, tables
from pipeline.results.report import build_page
from pipeline.results.verdict import ClaimVerdict, within_verdict

TWIN_X = [1.0, 1.1, 0.9, 1.2, 1.05]  # five seeds of a number whose paper value is 1.0
TWIN_MARGIN = [0.30, 0.25, 0.40, 0.35, 0.20]  # five seeds of a claim's margin, mm
CLAIM = "shielding lowers the RMS"


def _hand_sd(values: list[float]) -> float:
    mean = sum(values) / len(values)
    return math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))


T_4 = 2.7764451051977987  # t(0.975, 4), from a table


def test_the_interval_against_a_hand_computation():
    s = _hand_sd([math.log(x) for x in TWIN_X])
    spread = one_run.log_spread_of(np.array(TWIN_X))
    assert spread.n == 5 and spread.s == pytest.approx(s, rel=1e-12)
    judged = one_run.one_run_ratio(1.5, 1.2, spread)
    centre = math.log(1.5 / 1.2)
    assert judged.ratio_low == pytest.approx(math.exp(centre - T_4 * s), rel=1e-9)
    assert judged.ratio_high == pytest.approx(math.exp(centre + T_4 * s), rel=1e-9)
    # exp(0.223 +- 0.316) = [0.91, 1.71]: straddles 1.25
    assert judged.verdict == "inconclusive"
    assert judged.reported_in_pi is (abs(centre) <= T_4 * s * math.sqrt(2))

    m = one_run.one_run_margin(0.5, one_run.spread_of(np.array(TWIN_MARGIN)))
    half = T_4 * _hand_sd(TWIN_MARGIN)
    assert (m.low, m.high) == (pytest.approx(0.5 - half), pytest.approx(0.5 + half))
    assert m.verdict == "holds" and m.n == 1  # 0.5 - 0.218 > 0
    assert one_run.one_run_margin(-0.5, one_run.spread_of(np.array(TWIN_MARGIN))).verdict \
        == "contradicted"
    assert one_run.one_run_margin(0.1, one_run.spread_of(np.array(TWIN_MARGIN))).verdict \
        == "inconclusive"


def test_each_band_of_item_11_is_reachable_from_one_run():
    tight = one_run.Spread(0.01, 5)
    assert one_run.one_run_ratio(1.0, 1.0, tight).verdict == "reproduced"
    assert one_run.one_run_ratio(1.6, 1.0, tight).verdict == "deviates"
    assert one_run.one_run_ratio(3.0, 1.0, tight).verdict == "contradicted"
    assert one_run.one_run_ratio(0.0, 1.0, tight).verdict == "-"
    assert one_run.one_run_within(0.5, 0.0, 1.0, tight).verdict == "holds"
    assert one_run.one_run_within(1.5, 0.0, 1.0, tight).verdict == "contradicted"
    assert one_run.one_run_within(0.98, 0.0, 1.0, tight).verdict == "inconclusive"
    assert within_verdict(0.2, 0.4, 0.0, 1.0) == "holds"
    assert within_verdict(-0.2, 0.4, 0.0, 1.0) == "inconclusive"
    assert within_verdict(1.2, 1.4, 0.0, 1.0) == "contradicted"
    assert one_run.log_spread_of(np.array([1.0, -1.0])) is None
    assert one_run.spread_of(np.array([1.0])) is None


def _tables(seeds: list[int], x: list[float], margin: list[float]):
    values = pd.DataFrame({"experiment": "trajectory", "condition": "circle", "metric": "rms_mm",
                           "reported": 1.0, "seed": seeds, "value": x})
    arms = {"margin": pd.Series(margin, index=seeds)}
    found = [claims_mod.Claim(CLAIM, bool(np.mean(margin) > 0), "synthetic",
                              ClaimVerdict("-", float(np.mean(margin)), n=len(seeds)),
                              per_seed=arms)]
    rows = paper.rows_from_per_seed(values, deviations=[])
    return rows, claims_mod.claims_frame(found, deviations=[]), \
        rederive.per_seed_table(values, found)


def test_a_one_seed_run_gets_a_verdict_and_the_label(tmp_path):
    _, _, twin = _tables(list(range(5)), [1.0, 1.02, 0.98, 1.01, 0.99], TWIN_MARGIN)
    rows, claims, per_seed = _tables([0], [1.02], [0.5])
    assert rows["verdict"].iloc[0] == "-" and claims["verdict"].iloc[0] == "-"
    rows, claims = one_run.judge_one_run(rows, claims, per_seed, twin)
    assert rows["verdict"].iloc[0] == "reproduced"  # exp(0.0198 +- 2.776 * 0.0158): in band
    assert rows["basis"].iloc[0] == one_run.BASIS and claims["basis"].iloc[0] == one_run.BASIS
    assert claims["verdict"].iloc[0] == "holds"
    assert claims["margin_low"].iloc[0] == pytest.approx(0.5 - T_4 * _hand_sd(TWIN_MARGIN))
    tables.write_tables(rows, claims, tmp_path)
    md = (tmp_path / "results.md").read_text()
    assert f"reproduced ({one_run.BASIS})" in md and f"holds ({one_run.BASIS})" in md
    assert "1 of the 1 statements and 1 of the 1 reported numbers" in md
    assert "(0 of the 1 rest on a 95 % interval" in md  # not on its own seeds
    back = pd.read_csv(tmp_path / "claims.csv")
    assert back["basis"].iloc[0] == one_run.BASIS
    page = build_page(rows, claims)
    assert page.count(one_run.BASIS) >= 3  # both tables and the verdict's sentence


def test_a_row_without_a_verdict_gets_none_from_one_run():
    """A trajectory maximum (NO_VERDICT_ROWS: its duration is assumed) with one seed
    stays ``-`` even where the twin has its spread."""
    values = pd.DataFrame({"experiment": "trajectory", "condition": "circle/shield",
                           "metric": "max", "reported": 0.38, "seed": list(range(5)),
                           "value": [0.40, 0.41, 0.39, 0.42, 0.38]})
    twin = rederive.per_seed_table(values, [])
    one = values.iloc[:1]
    rows = paper.rows_from_per_seed(one, deviations=[])
    rows, _ = one_run.judge_one_run(rows, claims_mod.claims_frame([], deviations=[]),
                                    rederive.per_seed_table(one, []), twin)
    assert ("trajectory", "max") in paper.NO_VERDICT_ROWS
    assert rows["verdict"].iloc[0] == "-" and rows["basis"].iloc[0] == ""


def test_seeds_of_its_own_keep_items_11_and_12():
    _, _, twin = _tables(list(range(5)), TWIN_X, TWIN_MARGIN)
    rows, claims, per_seed = _tables([0, 1], [1.02, 0.4], [0.5, -0.6])
    before = rows["verdict"].iloc[0]
    rows, claims = one_run.judge_one_run(rows, claims, per_seed, twin)
    assert rows["verdict"].iloc[0] == before and (rows["basis"] == "").all()
    assert (claims["basis"] == "").all()
    assert one_run.headline_note(rows, claims) == ""


def test_the_twins_first_seed_alone_is_judged_by_the_committed_spread():
    """The committed default run cut to its first seed: every number with a positive
    reported value gets a verdict and the label."""
    twin = one_run.load_twin()
    one = twin[(twin["seed"] <= 0) | twin["seed"].isna()]  # -1: a value of no seed
    rows, claims = rederive.rederive(one)
    one_seed = rows[(rows["reported"] > 0) & (rows["n_seeds"] == 1)]
    none = one_seed.apply(lambda r: (r["experiment"], r["metric"]) in paper.NO_VERDICT_ROWS,
                          axis=1)
    judged, unjudged = one_seed[~none], one_seed[none]
    assert len(judged) and (judged["basis"] == one_run.BASIS).all()
    assert (judged["verdict"] != "-").all()
    # the trajectory maxima and the control times take no verdict in any mode
    assert len(unjudged) and (unjudged["verdict"] == "-").all()
    assert (unjudged["basis"] == "").all()
    counted = claims[claims["counted"] == "claim"]
    assert (counted["basis"] == one_run.BASIS).sum() >= len(counted) // 2
