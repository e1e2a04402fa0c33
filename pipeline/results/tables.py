"""Results tables: reproduced-vs-reported rows and claims as CSV, Markdown and LaTeX.

``write_tables(rows, claims, out_dir)`` writes ``results.csv`` and ``claims.csv`` (the
rows and the claims, machine readable), ``results.md`` (rows, claims and deviations as
GitHub tables) and ``results.tex`` (booktabs tables). Numbers are shown with three
significant digits.

The second readings on this host's measured compute (the loop's wall clock: no two hosts
share them) go to ``host.csv`` and ``host_per_seed.csv`` instead, beside the others and
ignored by git, so that a fresh run leaves the tracked tables as they were; the tracked
tables say where they are, and the report page shows them.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from pipeline.results.verdict import CLAIM_VERDICTS, VERDICTS

HOST_MARK = "measured compute"  # in a claim's name: its values are this host's wall clock
HOST_CLAIMS, HOST_PER_SEED = "host.csv", "host_per_seed.csv"
SHOWN = ["experiment", "condition", "metric", "reported", "reproduced", "95% CI", "seeds",
         "ratio", "ratio 95% t-CI", "verdict", "reported in 1-seed PI"]
TEX_ESCAPES = {"\\": r"\textbackslash{}", "_": r"\_", "%": r"\%", "&": r"\&", "#": r"\#",
               "$": r"\$", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
               "^": r"\textasciicircum{}"}


def fmt(value: object) -> str:
    """Three significant digits for floats, '-' for NaN, else ``str``."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.3g}"
    return str(value)


def display_rows(rows: pd.DataFrame) -> pd.DataFrame:
    """The rows as strings, with the CI in one column."""
    return pd.DataFrame({
        "experiment": rows["experiment"], "condition": rows["condition"],
        "metric": rows["metric"], "reported": rows["reported"].map(fmt),
        "reproduced": rows["reproduced"].map(fmt),
        "95% CI": [f"[{fmt(lo)}, {fmt(hi)}]" for lo, hi in zip(rows["ci_low"], rows["ci_high"],
                                                                  strict=True)],
        "seeds": rows["n_seeds"].astype(int).astype(str), "ratio": rows["ratio"].map(fmt),
        "ratio 95% t-CI": [f"[{fmt(lo)}, {fmt(hi)}]" if not math.isnan(lo) else "-"
                           for lo, hi in zip(rows["ratio_low"], rows["ratio_high"],
                                             strict=True)],
        "verdict": with_basis(rows),
        "reported in 1-seed PI": rows["reported_in_pi"].map(
            lambda v: "-" if v is None or v != v else fmt(bool(v))),
    }, columns=SHOWN)


def with_basis(frame: pd.DataFrame) -> pd.Series:
    """The verdicts, each with what it rests on where that is not the run's own seeds
    (``basis``, readings item 20)."""
    return frame["verdict"] + basis_of(frame).map(lambda b: f" ({b})" if b else "")


def basis_of(frame: pd.DataFrame) -> pd.Series:
    """The ``basis`` column ('' where absent or empty)."""
    return frame["basis"].fillna("") if "basis" in frame else pd.Series("", frame.index)


def consistent_lines(claims: pd.DataFrame, title: str = "the consistent twins",
                     match: str = "the history match (figures/consistent.md, readings "
                     "item 21)") -> list[str]:
    """The section on the verdict per statement over a match's members (results.md's over
    item 21's; ``title`` and ``match`` name another's)."""
    table = consistent_section(claims)
    if table is None:
        return []
    counted = claims[claims["counted"] == "claim"]
    members = [c.removeprefix("verdict_") for c in claims.columns
               if c.startswith("verdict_") and c != "verdict_consistent"]
    return [f"## Over {title}", "",
            f"Each member of {match} judged as the default twin is:", "",
            *[f"- {m}: {count_line(counted[f'verdict_{m}'])}" for m in members], "",
            "Each counted statement over the members: how many give each verdict, and for "
            "\"depends\" the stump that best separates them, with how many inputs, each "
            "alone, separate them as well (the stump names a mechanism only when few do), "
            "and its cause (readings item 22): a seed's policy failure when the members "
            "left, once those with a seed that fails a path of the statement's stage are set "
            "aside, agree; the members' physics when they still split.",
            "", markdown_table(table), ""]


def markdown_table(frame: pd.DataFrame) -> str:
    """A GitHub table of string cells (pipes escaped)."""
    cells = frame.astype(str).map(lambda c: c.replace("|", r"\|"))
    lines = ["| " + " | ".join(frame.columns) + " |", "|" + "---|" * len(frame.columns)]
    lines += ["| " + " | ".join(row) + " |" for row in cells.itertuples(index=False)]
    return "\n".join(lines)


def tex_escape(text: str) -> str:
    """Escape LaTeX special characters."""
    return "".join(TEX_ESCAPES.get(ch, ch) for ch in text)


def tex_table(frame: pd.DataFrame, caption: str, align: str) -> str:
    """A booktabs table of string cells."""
    body = [" & ".join(tex_escape(str(c)) for c in row) + r" \\"
            for row in frame.itertuples(index=False)]
    return "\n".join([
        r"\begin{table}[t]", r"\centering", rf"\caption{{{tex_escape(caption)}}}",
        rf"\begin{{tabular}}{{{align}}}", r"\toprule",
        " & ".join(tex_escape(c) for c in frame.columns) + r" \\", r"\midrule", *body,
        r"\bottomrule", r"\end{tabular}", r"\end{table}"])


def claims_display(claims: pd.DataFrame) -> pd.DataFrame:
    """Claims as strings: ``passed`` yes/no, the verdict with its effect and the 95 %
    t-interval of the per-seed margin in one column."""
    section = claims["section"] if "section" in claims else pd.Series("", index=claims.index)
    return pd.DataFrame({
        "claim": claims["claim"], "section": section.fillna("").astype(str),
        "seed means hold": claims["passed"].map(fmt),
        "verdict over seeds": with_basis(claims),
        "effect [95% CI]": [f"{fmt(e)} [{fmt(lo)}, {fmt(hi)}]" if lo == lo else fmt(e)
                            for e, lo, hi in zip(claims["effect"], claims["margin_low"],
                                                 claims["margin_high"], strict=True)],
        "seeds": claims["n_seeds"].astype(int).astype(str), "counted": claims["counted"],
        "significantly (>= 10 %)": (claims["significant"].fillna("").astype(str)
                                    if "significant" in claims else ""),
        "detail": claims["detail"], "deviation": claims["deviation"]})


def own_interval(frame: pd.DataFrame) -> pd.Series:
    """Which verdicts rest on the run's own seeds (not on the twin's spread, item 20)."""
    return (frame["verdict"] != "-") & (basis_of(frame) == "")


def note_lines(rows: pd.DataFrame, claims: pd.DataFrame) -> list[str]:
    """Item 20's sentence and a blank line, or nothing (:mod:`pipeline.results.one_run`)."""
    from pipeline.results.one_run import headline_note

    note = headline_note(rows, claims)
    return [note, ""] if note else []


SAID = {"holds": "hold", "inconclusive": "inconclusive", "contradicted": "contradicted"}
KMOC_NAMES = {"2d": "2-D loop", "feedforward": "feed-forward", "open": "open loop"}


def count_line(verdicts: pd.Series) -> str:
    """``a hold, b inconclusive, c contradicted (of n)`` of counted verdicts."""
    by = verdicts.value_counts()
    return (", ".join(f"{by.get(v, 0)} {SAID[v]}" for v in CLAIM_VERDICTS)
            + f" (of {len(verdicts)})")


def reading_counts(claims: pd.DataFrame) -> list[str]:
    """The headline under KMOC's primary reading, then one line per other reading
    (docs/readings.md item 16): each counted KMOC-dependent row judged by that reading's
    sensitivity row instead."""
    counted = claims[claims["counted"] == "claim"]
    lines = [f"Under KMOC's 3-D step (primary): {count_line(counted['verdict'])}"]
    if "kmoc" not in claims:
        return lines
    for reading, name in KMOC_NAMES.items():
        rows = claims[claims["kmoc"] == reading]
        if rows.empty:
            continue
        instead = dict(zip(rows["reading_of"], rows["verdict"], strict=True))
        verdicts = counted["claim"].map(instead).fillna(counted["verdict"])
        lines.append(f"Under KMOC's {name}: {count_line(verdicts)}")
    return lines


def host_measured(names: pd.Series) -> pd.Series:
    """Which claim names are second readings on this host's measured compute."""
    return names.fillna("").astype(str).str.contains(HOST_MARK, regex=False)


def write_tables(rows: pd.DataFrame, claims: pd.DataFrame, out_dir: str | Path,
                 per_seed: pd.DataFrame | None = None,
                 seeds: pd.DataFrame | None = None, matches: list[str] = ()) -> list[Path]:
    """Write ``results.csv``, ``claims.csv`` (machine readable, for
    ``python -m pipeline.results.diff``), ``results.md`` and ``results.tex`` under
    ``out_dir``; the host's measured-compute claims to ``host.csv`` (and their
    per-seed lines to ``host_per_seed.csv``) instead (see the module docstring); ``seeds``
    (default ``per_seed``) is only read, for the seeds that fail a path
    (:mod:`pipeline.results.seed_outliers`); ``matches`` the history matches' lines per
    twin family and reading (:func:`pipeline.results.publish.match_lines`)."""
    from pipeline.results import seed_outliers

    seeds = per_seed if seeds is None else seeds
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv, md, tex = out / "results.csv", out / "results.md", out / "results.tex"
    claims_csv, host_csv = out / "claims.csv", out / HOST_CLAIMS
    rows.to_csv(csv, index=False, float_format="%.6g")
    on_host = host_measured(claims["claim"])
    claims, host = claims[~on_host], claims[on_host]
    claims.to_csv(claims_csv, index=False, float_format="%.6g")
    host.to_csv(host_csv, index=False, float_format="%.6g")
    extra = [host_csv]
    if per_seed is not None:  # what python -m pipeline.results.rederive reads
        lines = (per_seed["kind"] == "claim") & host_measured(per_seed["claim"])
        extra += [out / "per_seed.csv", out / HOST_PER_SEED]
        per_seed[~lines].to_csv(extra[1], index=False, float_format="%.10g")
        per_seed[lines].to_csv(extra[2], index=False, float_format="%.10g")

    shown = display_rows(rows)
    deviations = rows[rows["deviation"] != ""]
    passed = int(claims["passed"].sum())
    counted = claims[claims["counted"] == "claim"]
    n_seeds = int(counted["n_seeds"].max()) if len(counted) else 0
    headline = "## The paper's statements: " + count_line(counted["verdict"])
    own = own_interval(counted)  # not the one-run verdicts on the twin's spread (item 20)
    on_seeds = int((own & (counted["n_seeds"] >= 2)).sum())
    exact = int((own & (counted["n_seeds"] < 2)).sum())
    claim_line = (f"Each statement of data/paper/claims.yaml once, judged over seeds "
                  f"({on_seeds} of the {len(counted)} rest on a 95 % interval over up to "
                  f"{n_seeds} seeds, {exact} on a deterministic comparison; the rules are "
                  f"docs/readings.md items 12, 13, 15 and 16-19; an interval that straddles "
                  f"its threshold is "
                  f"inconclusive). Beside them, not counted: "
                  f"{int((claims['counted'] == 'sensitivity').sum())} second readings "
                  f"(sensitivity), {int((claims['counted'] == 'summary').sum())} summary "
                  f"rows and {int((claims['counted'] == 'no_verdict').sum())} statement(s) "
                  f"shown without a verdict (counted no_verdict, readings item 10). By seed "
                  f"means alone, {passed} of {len(claims)} rows hold."
                  + (f" {len(host)} more second readings measure this host's compute (the "
                     f"loop's wall clock, which no two hosts share): they are in {HOST_CLAIMS} "
                     f"beside this file, not tracked, and on the report page."
                     if len(host) else ""))
    counts = rows["verdict"].value_counts()
    judged = ", ".join(f"{counts.get(v, 0)} {v}" for v in VERDICTS)
    md_parts = ["# Results: the paper's statements and numbers, reproduced", "",
                headline, "", *[f"- {line}" for line in reading_counts(claims)],
                *([f"- {c}"] if (c := consistent_count_line(claims)) else []), "",
                claim_line, "", *note_lines(rows, claims),
                markdown_table(claims_display(claims)), "",
                *consistent_lines(claims),
                *(["## The history matches, per twin family", "",
                   "Which twins the paper's KMOC numbers leave (readings items 21-23; "
                   "figures/consistent.md, figures/consistent_emulated.md):", "",
                   *[f"- {line}" for line in matches], ""] if matches else []),
                *seed_outliers.lines(seeds),
                "## Reported numbers", "",
                "Seed means with 95 % percentile bootstrap CIs over seeds; "
                "ratio = reproduced / reported. The verdict judges the 95 % t-interval of "
                "the per-seed log ratio against the bands 0.8-1.25 and 0.5-2 "
                "(docs/readings.md item 11; a straddled edge is inconclusive).", "",
                f"Reported numbers: {judged} (of {len(rows)} rows; "
                f"{int(own_interval(rows).sum())} rest on an interval over seeds).", "",
                markdown_table(shown), "", "## Deviations", ""]
    md_parts += ([markdown_table(deviations[["experiment", "condition", "metric", "deviation"]])]
                 if len(deviations) else ["No number listed."])
    md.write_text("\n".join(md_parts) + "\n")

    tex.write_text("\n\n".join([
        tex_table(shown, "Reproduced against reported (seed mean, 95% bootstrap CI)",
                  "lllrrrrrrlc"),
        tex_table(claims_display(claims), "The paper's statements", "llcllllp{0.3\\linewidth}ll"),
    ]) + "\n")
    return [csv, claims_csv, md, tex, *extra]


def consistent_count_line(claims: pd.DataFrame,
                          title: str = "the consistent twins") -> str | None:
    """The headline over the consistent twins: of the counted statements, how many hold,
    are inconclusive or contradicted on every member, depend on it, or are not judged
    over seeds on some member; None when no member has run."""
    if "verdict_consistent" not in claims:
        return None
    counted = claims[claims["counted"] == "claim"]
    by = counted["verdict_consistent"].fillna("").astype(str).value_counts()
    parts = [f"{by.get(f'{v} on every member', 0)} {said} on every member" for v, said in
             (("holds", "hold"), ("inconclusive", "inconclusive"),
              ("contradicted", "contradicted"))]
    parts.append(f"{by.get('depends', 0)} depend on the member")
    if by.get("", 0):
        # a '-' on some member, or no value: a member's committed per-seed file that
        # predates the statement (it gains one when the member's stages are collected again)
        parts.append(f"{by['']} not judged on every member")
    members = str(counted["consistent_members"].iloc[0]) if len(counted) else "0"
    return (f"Over {title} ({members} members run): " + ", ".join(parts)
            + f" (of {len(counted)})")


def consistent_section(claims: pd.DataFrame) -> pd.DataFrame | None:
    """The counted statements over the consistent twins, as ``results.md`` shows them
    (None when no member has run)."""
    if "verdict_consistent" not in claims:
        return None
    counted = claims[claims["counted"] == "claim"]
    return pd.DataFrame({"statement": counted["claim"], "default twin": counted["verdict"],
                         "consistent twins": counted["verdict_consistent"],
                         "members": counted["consistent_tally"],
                         "split (readings item 21)": counted["consistent_split"],
                         "cause (readings item 22)": counted["consistent_cause"]})
