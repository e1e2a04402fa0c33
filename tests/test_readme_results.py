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


def test_the_readme_gives_the_emulated_matchs_headline():
    """readings item 22's headline lines (figures/consistent_emulated.md, section Headline:
    the region, the verdict over its members, the default twin's implausibility) are the
    README's, word for word."""
    md = (ROOT / "figures" / "consistent_emulated.md").read_text()
    head = md.split("\n## Headline\n", 1)[1].split("\n## ", 1)[0]
    lines = [" ".join(line[2:].split()) for line in head.splitlines() if line.startswith("- ")]
    assert lines and lines[0].startswith("With emulators (readings item 22)")
    readme = _readme()
    for line in lines:
        assert line in readme, f"the README lacks consistent_emulated.md's line {line!r}"


def _history() -> dict[str, str]:
    """The rule history's table (docs/readings.md, "When each rule was set", the rules of
    the verdict): each rule's first cell -> its answer to "numbers under it committed
    before?"."""
    readings = (ROOT / "docs" / "readings.md").read_text()
    part = readings.split("\n## When each rule was set\n", 1)[1].split(
        "**The statements of data/paper/claims.yaml.**", 1)[0]
    rows = [line.split(" | ") for line in part.splitlines() if line.startswith("| ")
            and not line.startswith("| rule ")]
    return {cells[0].lstrip("| ").strip(): cells[-1].rstrip(" |") for cells in rows}


# the rules the README names as set after numbers under them, and their rows in the history
README_AFTER = {"the 3-D KMOC step after the 2-D loop's rows": "item 14",
                "the K = 0.5 mm grid after the first sweep": "the shield sweep's grid",
                "the simulated convergence made a second reading after it failed":
                    "claims.yaml",
                "the rules of items 11 and 12 after the seed-mean ratios": "item 11"}
BEFORE_NUMBERS = re.compile(
    r"(?:fixed|set|written|defined|chosen|came|decided)[^.;]{0,80}?before[^.;]{0,40}?"
    r"(?:numbers|results|values|data|ratios|means|margins|were seen|looking)", re.I)


def test_the_readmes_rule_order_is_the_rule_historys():
    """What the README says of when its rules were set agrees with the rule history's
    table: no rule is said to precede its numbers (only its verdicts); each rule it names
    as set after numbers is a row answering yes or partly; and it says "several" only
    while at least two rows do."""
    readme = _readme()
    history = _history()
    assert len(history) >= 10, "the rule history's table is read"
    claimed = BEFORE_NUMBERS.findall(readme)
    assert not claimed, f"the README says a rule came before its numbers: {claimed}"
    assert "before their verdicts were computed" in readme
    seen = [k for k, v in history.items() if v.startswith(("yes", "partly"))]
    for phrase, row in README_AFTER.items():
        assert phrase in readme, f"the README lists {phrase!r} as set after numbers"
        matches = [k for k in history if k.startswith(row)]
        assert matches, f"no row {row!r} in the rule history"
        assert all(history[k].startswith(("yes", "partly")) for k in matches), (
            f"the README says {phrase!r}, the history's row {matches} says no")
    if "though several after numbers" in readme:
        assert len(seen) >= 2
    unseen = [k for k, v in history.items() if v.startswith("no")]
    for phrase in README_AFTER:
        assert not any(phrase.startswith(k) for k in unseen)
