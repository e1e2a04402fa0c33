"""Seeds that fail a path (docs/readings.md item 17), on hand-made per-seed tables."""

from __future__ import annotations

import pandas as pd

from pipeline.results import seed_outliers


def _table(condition: str, values: list[float], metric: str = "rms") -> pd.DataFrame:
    return pd.DataFrame({"kind": "row", "experiment": "payload", "condition": condition,
                         "metric": metric, "reported": 0.3, "seed": range(len(values)),
                         "value": values})


def test_a_seed_over_three_medians_is_listed_and_one_at_three_is_not():
    table = pd.concat([_table("circle/madqn", [0.3, 0.31, 0.29, 0.3, 0.931]),
                       _table("square/madqn", [0.25, 0.25, 0.25, 0.25, 0.75]),  # exactly 3x
                       _table("point/30g", [0.3, 0.3, 0.3, 0.3, 5.0]),  # a point, no path
                       _table("circle/kmoc", [0.3, 0.3, 0.3, 0.3, 5.0], metric="max")])
    found = seed_outliers.outliers(table, "m09")
    assert found[["twin", "condition", "seed"]].values.tolist() == [["m09", "circle/madqn", 4]]
    assert found["ratio"].iloc[0] == 0.931 / 0.3


def test_the_section_lists_each_twin_and_says_none_when_none():
    fine = _table("circle/madqn", [0.3, 0.31, 0.29])
    lines = seed_outliers.lines(fine, members={})
    assert lines[0] == "## Seeds that fail a path" and "None." in lines
    bad = _table("circle/madqn", [0.3, 16.7, 0.29])
    lines = seed_outliers.lines(fine, members={"m06": bad})
    assert any(line.startswith("| m06 | payload | circle/madqn | 1 | 16.7 |") for line in lines)
    assert seed_outliers.lines(None) == []


def test_the_page_section_reads_the_per_seed_table_beside_the_tables(tmp_path):
    _table("circle/madqn", [0.3, 16.7, 0.29]).to_csv(tmp_path / "per_seed.csv", index=False)
    html = seed_outliers.html_section(tmp_path)
    assert html.startswith('<section id="outliers">') and "<td>16.7</td>" in html
    empty = tmp_path / "empty"
    empty.mkdir()
    assert seed_outliers.html_section(empty) == ""
