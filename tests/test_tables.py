"""reproduce(), claims() and the results tables on synthetic summaries with known values."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import yaml

# the factory is shared with the figure tests (tests/ is on sys.path under pytest)
from synthetic import synthetic_summaries

from pipeline.results import claims as claims_mod
from pipeline.results import paper, tables

REPORTED = paper.load_reported()


def _rows(summaries, deviations=()):
    return paper.reproduce(summaries, REPORTED, deviations=list(deviations))


def _row(rows: pd.DataFrame, experiment: str, condition: str, metric: str) -> pd.Series:
    hit = rows[(rows.experiment == experiment) & (rows.condition == condition)
               & (rows.metric == metric)]
    assert len(hit) == 1, (experiment, condition, metric)
    return hit.iloc[0]


def _claim(table: pd.DataFrame, text: str) -> pd.Series:
    hit = table[table["claim"].str.contains(text, regex=False)]
    assert len(hit) == 1, text
    return hit.iloc[0]


@pytest.fixture(scope="module")
def baseline():
    summaries = synthetic_summaries()
    rows = _rows(summaries)
    return summaries, rows, claims_mod.claims(summaries, rows)


def test_reproduce_recovers_known_values(baseline):
    _, rows, _ = baseline
    assert _row(rows, "trajectory", "circle/shield", "rms").reproduced == pytest.approx(0.31)
    assert _row(rows, "hw_train", "madqn", "rms_after_25").reproduced == pytest.approx(2.23)
    assert _row(rows, "hw_train", "madqn", "rolling_error_after_100").reproduced == \
        pytest.approx(0.25)
    assert _row(rows, "payload", "point/30g", "rms").reproduced == pytest.approx(0.31)
    assert _row(rows, "foam", "point/10,16/shield", "max_final_error").reproduced == \
        pytest.approx(0.90)
    assert _row(rows, "collision", "circle/rod", "max_error_contact_2").reproduced == \
        pytest.approx(0.62)
    # the lead-in (error 10 mm) is not part of the tracked path
    assert _row(rows, "trajectory", "infinity/no_shield", "max").reproduced < 1.0
    reduction = _row(rows, "trajectory", "circle", "shield_reduction_pct")
    assert reduction.reproduced == pytest.approx(100 * (1 - 0.31 / 0.68))
    assert _row(rows, "hw_train", "dqn/madqn", "train_time_ratio").reproduced == \
        pytest.approx(200 / 60)
    assert _row(rows, "hw_train", "dqn", "converged_within_100").reproduced == 0.0
    assert set(rows["n_seeds"]) == {3}
    assert not rows["experiment"].isin(["hyperparameters", "robot"]).any()


def test_ci_brackets_the_seed_mean(baseline):
    _, rows, _ = baseline
    assert (rows.ci_low <= rows.reproduced + 1e-12).all()
    assert (rows.reproduced <= rows.ci_high + 1e-12).all()
    assert (rows.ci_low < rows.ci_high).sum() > len(rows) // 2  # seeds do differ


def test_claims_hold_on_paper_like_data(baseline):
    _, _, table = baseline
    # the statements; their second readings (a band at the paper's own level, say) and the
    # summary rows (every maximum, which the synthetic paths do not imitate) may differ
    judged = table[table["counted"] == "claim"]
    assert judged["passed"].all(), judged[~judged["passed"]].to_string()
    assert (table["counted"] == "summary").sum() == 2
    assert len(table) >= 20


@pytest.mark.parametrize(("levels", "claim"), [
    ({("trajectory", "square/shield"): 0.9}, "shielding lowers the square RMS"),
    ({("foam", "line/y12/madqn_shield"): 0.9}, "beats kmoc: foam line y12"),
    ({("nitinol", "circle/kmoc"): 0.3}, "MADQN beats KMOC: nitinol circle"),
    ({("payload", "point/10g"): 0.4}, "payload point RMS < 0.35 mm at 10 g"),
    ({("hw_train", "dqn"): 0.1}, "hw_train: MADQN converges within 100 episodes, single"),
    ({("sim_train", "dqn"): 0.1}, "sim_train: MADQN needs fewer steps"),
    ({("trajectory", "infinity/shield"): 1.2}, "every shielded RMS < 1 mm"),
])
def test_claims_fail_when_the_data_contradicts_them(baseline, levels, claim):
    summaries = synthetic_summaries(levels)
    if claim.startswith("sim_train: MADQN needs fewer"):  # DQN arrives early: fewer steps
        eps = summaries["sim_train"].episodes
        eps.loc[eps.controller == "dqn", "steps"] = 20
    table = claims_mod.claims(summaries, baseline[1])  # these claims read the frames, not rows
    assert not _claim(table, claim).passed


def test_contact_claim_fails_and_missing_stage_is_not_passed(baseline):
    summaries, rows, _ = baseline
    steps = summaries["collision"].steps.copy()
    steps.loc[steps.t_s == 150.0, "error_mm"] = 1.5
    broken = {**summaries, "collision": paper.Summary(steps, summaries["collision"].episodes,
                                                      summaries["collision"].meta)}
    assert not _claim(claims_mod.claims(broken, rows), "during rod contact 1").passed
    without = {k: v for k, v in summaries.items() if k != "collision"}
    for text in ("during rod contact 1", "recovers after rod contact 2"):
        row = _claim(claims_mod.claims(without, rows), text)
        assert not row.passed and "not checked" in row.detail


def test_factor_two_claim_and_deviations():
    summaries = synthetic_summaries({("nitinol", "square/madqn"): 3 * 0.45})
    rows = _rows(summaries)
    every = "maximum within a factor of 2 of the reported value"
    factor = every + ", listed deviations aside"
    table = claims_mod.claims(summaries, rows)
    assert not _claim(table, factor).passed
    assert not table[table["claim"].str.endswith(every)].iloc[0].passed
    reason = "the twin's nitinol model is stiffer than the robot"
    deviation = {"experiment": "nitinol", "condition": "square/madqn", "metric": "rms",
                 "reason": reason}
    maxima = {"experiment": "trajectory", "condition": "infinity/no_shield", "metric": "max",
              "reason": "the synthetic paths' maxima are not paper-like"}
    rows = _rows(summaries, [deviation, maxima])
    assert _row(rows, "nitinol", "square/madqn", "rms").deviation == reason
    assert (rows["deviation"] != "").sum() == 2
    table = claims_mod.claims(summaries, rows)
    row = _claim(table, factor)
    assert row.passed and "aside: nitinol square/madqn rms" in row.detail
    assert not table[table["claim"].str.endswith(every)].iloc[0].passed  # all rows still


def test_deviation_files(tmp_path):
    assert paper.load_deviations(tmp_path / "missing.yaml") == []
    assert isinstance(paper.load_deviations(), list)
    path = tmp_path / "dev.yaml"
    path.write_text(yaml.safe_dump([{"experiment": "foam", "reason": "foam differs"}]))
    devs = paper.load_deviations(path)
    assert paper.deviation_reason(devs, "foam", "point/0,8/shield", "rms") == "foam differs"
    assert paper.deviation_reason(devs, "payload", "point/0g", "rms") == ""


def test_tables_are_written_and_parse_back(baseline, tmp_path):
    _, rows, table = baseline
    rows = rows.assign(deviation=np.where(rows.index == 0, "a listed reason", ""))
    written = tables.write_tables(rows, table, tmp_path)
    assert [p.name for p in written] == ["results.csv", "claims.csv", "results.md",
                                         "results.tex", "host.csv"]
    # this host's measured compute beside the tracked tables, never in them
    host = pd.read_csv(tmp_path / "host.csv")
    kept = pd.read_csv(tmp_path / "claims.csv")
    assert len(host) >= 2 and host["claim"].str.contains("measured compute").all()
    assert not kept["claim"].str.contains("measured compute").any()
    assert len(host) + len(kept) == len(table)
    assert "host.csv" in (tmp_path / "results.md").read_text()
    back = pd.read_csv(tmp_path / "results.csv", keep_default_na=False)
    assert len(back) == len(rows) and list(back.columns) == paper.ROW_COLUMNS
    assert back["reproduced"].astype(float).to_numpy() == pytest.approx(rows.reproduced, rel=1e-5)
    md = (tmp_path / "results.md").read_text()
    assert md.count("\n| ") >= len(rows) + len(kept) and "a listed reason" in md
    tex = (tmp_path / "results.tex").read_text()
    assert tex.count(r"\toprule") == 2 and r"rms\_after\_25" in tex
    assert tables.fmt(0.31234) == "0.312" and tables.fmt(float("nan")) == "-"


def test_every_row_carries_its_verdict_and_the_headline_counts_them(baseline, tmp_path):
    _, rows, table = baseline
    from pipeline.results.verdict import VERDICTS, judge_ratio

    assert set(rows["verdict"]) <= {*VERDICTS, "-"}
    row = _row(rows, "trajectory", "circle/shield", "rms")
    assert row.verdict != "-" and row.ratio_low <= row.ratio <= row.ratio_high * (1 + 1e-9)
    # a reported 0 cannot take a ratio
    zero = rows[rows["reported"] == 0]
    assert (zero["verdict"] == "-").all()
    assert judge_ratio(np.array([0.30, 0.31, 0.32]), 0.31).verdict == "reproduced"
    tables.write_tables(rows, table, tmp_path)
    md = (tmp_path / "results.md").read_text()
    counts = rows["verdict"].value_counts()
    assert f"{counts.get('reproduced', 0)} reproduced" in md and " verdict |" in md
    # the headline is the verdict on the paper's statements (counted rows only)
    headline = md.splitlines()[2]
    counted = table[table["counted"] == "claim"]
    assert headline.startswith("## The paper's statements: ")
    assert f"{(counted['verdict'] == 'holds').sum()} hold," in headline
    assert headline.endswith(f"(of {len(counted)})")
    # then one line per KMOC reading (readings item 16), and the intervals it rests on
    assert md.splitlines()[4].startswith("- Under KMOC's 3-D step (primary): ")
    # the primary and each other reading of claims.KMOC_READINGS (feed-forward dropped:
    # at gain 1 it is the 2-D step, readings item 14)
    assert sum(line.startswith("- Under KMOC's ") for line in md.splitlines()) == \
        1 + len(claims_mod.KMOC_READINGS)
    assert "feed-forward" not in md
    exact = int((counted["rule"] == "exact").sum())
    assert f"{len(counted) - exact} of the {len(counted)} rest on a 95 % interval" in md
    assert f"{exact} on a deterministic comparison" in md
    # a maximum of an assumed duration and the control minutes take no verdict (item 17)
    assert (rows[rows["metric"].isin(["max", "control_time_min"])
                 & rows["experiment"].isin(["trajectory", "hw_train"])]["verdict"] == "-").all()


def test_diff_names_what_moved_between_two_runs(baseline, tmp_path, capsys):
    from pipeline.results import diff

    summaries, rows, table = baseline
    tables.write_tables(rows, table, tmp_path / "old")
    assert diff.main([str(tmp_path / "old"), str(tmp_path / "old")]) == 0
    worse = synthetic_summaries({("trajectory", "square/shield"): 0.9})
    rows2 = _rows(worse)
    tables.write_tables(rows2, claims_mod.claims(worse, rows2), tmp_path / "new")
    capsys.readouterr()
    assert diff.main([str(tmp_path / "old"), str(tmp_path / "new")]) == 1
    out = capsys.readouterr().out
    assert "shielding lowers the square RMS" in out and "square/shield" in out
    assert "circle/shield" not in out  # what did not move is not listed
    assert diff.main([str(tmp_path / "nowhere"), str(tmp_path / "new")]) == 2


def test_rederived_from_the_per_seed_file_equals_the_pipeline(baseline, tmp_path, capsys):
    """One command recomputes every row, claim and verdict from per_seed.csv alone."""
    from pipeline.results import rederive

    summaries, _, _ = baseline
    values = paper.per_seed_values(summaries, REPORTED)
    rows = paper.rows_from_per_seed(values)
    found = claims_mod.claim_records(summaries, rows)
    direct = claims_mod.claims_frame(found)
    tables.write_tables(rows, direct, tmp_path, rederive.per_seed_table(values, found))
    rederive.main([str(tmp_path / "per_seed.csv"), "--out", str(tmp_path / "again")])
    assert "rows" in capsys.readouterr().out
    rows2 = pd.read_csv(tmp_path / "again" / "results.csv", keep_default_na=False)
    claims2 = pd.read_csv(tmp_path / "again" / "claims.csv", keep_default_na=False)
    assert list(rows2["verdict"]) == list(rows["verdict"])
    assert rows2["reproduced"].astype(float).to_numpy() == pytest.approx(rows["reproduced"],
                                                                      rel=1e-5)
    assert rows2["ci_low"].astype(float).to_numpy() == pytest.approx(rows["ci_low"], rel=1e-5)
    host = pd.read_csv(tmp_path / "again" / "host.csv", keep_default_na=False)
    on_host = tables.host_measured(direct["claim"])
    assert list(host["claim"]) == list(direct[on_host]["claim"])  # host_per_seed.csv read
    assert list(host["verdict"]) == list(direct[on_host]["verdict"])
    direct = direct[~on_host].reset_index(drop=True)
    assert list(claims2["claim"]) == list(direct["claim"])
    assert list(claims2["verdict"]) == list(direct["verdict"])
    assert list(claims2["significant"]) == list(direct["significant"].fillna(""))
    assert [str(p) for p in claims2["passed"]] == [str(p) for p in direct["passed"]]


def test_reading_counts_judge_each_kmoc_statement_under_each_reading():
    claims = pd.DataFrame({
        "claim": ["a", "b", "b (2d)", "b (open)", "c"],
        "counted": ["claim", "claim", "sensitivity", "sensitivity", "claim"],
        "verdict": ["holds", "holds", "contradicted", "inconclusive", "-"],
        "kmoc": ["", "", "2d", "open", ""], "reading_of": ["", "", "b", "b", ""]})
    lines = tables.reading_counts(claims)
    assert lines[0].endswith("2 hold, 0 inconclusive, 0 contradicted (of 3)")
    assert lines[1] == "Under KMOC's 2-D loop: 1 hold, 0 inconclusive, 1 contradicted (of 3)"
    assert lines[2].endswith("1 hold, 1 inconclusive, 0 contradicted (of 3)")
