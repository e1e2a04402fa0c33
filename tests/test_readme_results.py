"""The README's Results paragraph: every count in it is the committed tables' count
(figures/claims.csv, figures/results.csv), and it says when its rules were set."""

from __future__ import annotations

import csv
import re
from collections import Counter

from pipeline.engine.cache import ROOT


def _readme() -> str:
    text = (ROOT / "README.md").read_text()
    results = text.split("## Results", 1)[1].split("\n## ", 1)[0]
    return " ".join(results.split())


def _rows(name: str) -> list[dict[str, str]]:
    with (ROOT / "figures" / name).open(newline="") as f:
        return list(csv.DictReader(f))


def test_the_readme_counts_are_the_tables_counts():
    readme = _readme()
    claims, results = _rows("claims.csv"), _rows("results.csv")
    counted = Counter(r["counted"] for r in claims)
    found = re.search(r"are (\d+) sensitivity rows", readme)
    assert found, "the Results paragraph counts the sensitivity rows"
    assert int(found.group(1)) == counted["sensitivity"]
    found = re.search(r"Of its (\d+) reported numbers, (\d+) are reproduced .*?, (\d+) deviates? "
                      r".*?, (\d+) are inconclusive, (\d+) are contradicted and (\d+) take no "
                      r"ratio", readme)
    assert found, "the Results paragraph counts the reported numbers by verdict"
    verdicts = Counter(r["verdict"] for r in results)
    assert [int(g) for g in found.groups()] == [
        len(results), verdicts["reproduced"], verdicts["deviates"], verdicts["inconclusive"],
        verdicts["contradicted"], verdicts["-"]]
    seeds = re.search(r"judged over (\d+) seeds", readme)
    assert seeds and int(seeds.group(1)) == max(int(float(r["n_seeds"])) for r in claims)


def test_the_readme_says_when_its_rules_were_set():
    readme = _readme()
    assert "fixed before their numbers were seen" not in readme
    assert "docs/readings.md#when-each-rule-was-set" in readme
    readings = (ROOT / "docs" / "readings.md").read_text()
    assert "\n## When each rule was set\n" in readings


def test_the_readme_headline_and_its_kmoc_lines_are_the_tables():
    readme = _readme()
    counted = [r["verdict"] for r in _rows("claims.csv") if r["counted"] == "claim"]
    c = Counter(counted)
    assert (f"of the paper's {len(counted)} statements, {c['holds']} hold, "
            f"{c['inconclusive']} are inconclusive and {c['contradicted']} are contradicted"
            in readme)
    md = (ROOT / "figures" / "results.md").read_text()
    lines = [line[2:] for line in md.splitlines() if line.startswith("- Under KMOC's")]
    from pipeline.results.claims import KMOC_READINGS

    assert len(lines) == 1 + len(KMOC_READINGS), \
        "results.md gives the count under each KMOC reading"
    for line in lines:
        assert line in readme, f"the README lacks results.md's line {line!r}"
    over = [line[2:] for line in md.splitlines() if line.startswith("- Over the consistent")]
    for line in over:  # the headline over the consistent twins, once they have run
        assert line in readme, f"the README lacks results.md's line {line!r}"
