"""The robustness map read in words: the README section "Which claims depend on which
assumptions", generated from the map's table (``robustness.csv``)."""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

HEADING = "## Which claims depend on which assumptions"


def _fmt(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def flips(table: pd.DataFrame) -> pd.DataFrame:
    """Rows whose verdict differs from the same claim's default verdict under the same
    assumption: ``claim, assumption, value, holds, margin, default_holds``."""
    default = (table[table["level"] == "default"]
               .drop_duplicates("claim").set_index("claim")["holds"])
    moved = table[table["level"] != "default"].copy()
    moved["default_holds"] = moved["claim"].map(default).astype(bool)
    return moved[moved["holds"] != moved["default_holds"]]


def reading(table: pd.DataFrame, skipped: Mapping[str, str] | None = None) -> str:
    """Markdown: what holds at default, which claims hold or fail at every value tried,
    and, per claim that depends on an assumption, the values that flip it."""
    if table.empty:
        return f"{HEADING}\n\nNo assumption was mapped.\n"
    default = table[table["level"] == "default"].drop_duplicates("claim")
    n_claims = len(default)
    n_points = table.groupby(["assumption", "level"]).ngroups - table["assumption"].nunique()
    changed = flips(table)
    lines = [HEADING, "",
             f"The map reran the claims' stages for {table['assumption'].nunique()} "
             f"assumptions at {n_points} values, one at a time with the rest at default "
             f"([figures/robustness.csv](figures/robustness.csv)). "
             f"At default {int(default['holds'].sum())} of {n_claims} claims hold.", ""]
    steady = [c for c in default["claim"] if c not in set(changed["claim"])]
    held = [c for c in steady if bool(default.set_index("claim").loc[c, "holds"])]
    failed = [c for c in steady if c not in held]
    if held:
        lines.append("Hold at every value tried: " + "; ".join(held) + ".")
    if failed:
        lines.append("Fail at every value tried: " + "; ".join(failed) + ".")
    if changed.empty:
        lines.append("No assumption flips a claim within its range.")
    else:
        lines += ["", "Depend on an assumption (the verdict at default, then the values "
                  "that flip it, with the margin in the claim's unit):", ""]
        for claim, rows in changed.groupby("claim", sort=False):
            verdict = "holds" if bool(rows["default_holds"].iloc[0]) else "fails"
            what = ", ".join(f"{r.assumption} = {_fmt(r.value)} "
                             f"({'holds' if r.holds else 'fails'}, margin {r.margin:+.3g})"
                             for r in rows.itertuples())
            lines.append(f"- {claim}: {verdict} at default; {what}.")
    if skipped:
        lines += ["", "Not mapped: " + "; ".join(f"{k} ({v})" for k, v in skipped.items())
                  + "."]
    return "\n".join(lines) + "\n"


AGAINST = "### The default column against the headline"


def against_headline(table: pd.DataFrame, headline: pd.DataFrame, sizes: str) -> str:
    """Markdown: where the map's default column (seed-mean checks at the map's reduced
    ``sizes``) differs from the headline run's claims table (``claims.csv``: ``claim,
    passed, verdict``), claim by claim, and why; or that they agree."""
    default = table[table["level"] == "default"].drop_duplicates("claim").set_index("claim")
    head = headline.drop_duplicates("claim").set_index("claim")
    shared = [c for c in default.index if c in head.index]
    differ = [c for c in shared if bool(default.loc[c, "holds"]) != bool(head.loc[c, "passed"])]
    lines = [AGAINST, "",
             f"The headline ([figures/results.md](figures/results.md)) runs the paper's sizes; "
             f"the map's points run {sizes}. Of {len(shared)} claims in both, the default "
             f"column's seed-mean check agrees with the headline's on "
             f"{len(shared) - len(differ)}."]
    if differ:
        lines += ["", "Where they differ (the headline's check and verdict, then the map's "
                  "default margin), the reduced sizes are why: a shorter run, fewer episodes "
                  "or samples behind the same measure:", ""]
        def at_map(c: str) -> str:
            m = default.loc[c, "margin"]
            if m != m:  # NaN: the measure needs more than the map's sizes give
                return "not checked at the map's sizes"
            return f"{'holds' if default.loc[c, 'holds'] else 'fails'} (margin {m:+.3g})"

        lines += [f"- {c}: headline {'holds' if head.loc[c, 'passed'] else 'fails'} "
                  f"({head.loc[c, 'verdict']}); map default {at_map(c)}" for c in differ]
    missing = [c for c in default.index if c not in head.index]
    if missing:
        lines += ["", "Not in the headline table: " + "; ".join(missing) + "."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """``python -m pipeline.results.robustness_text [TABLE]``: print :func:`reading` of the
    map's table (default ``figures/robustness.csv``, written by ``make robustness``)."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m pipeline.results.robustness_text",
                                 description="The robustness map's table read in words "
                                             "(markdown on stdout).")
    ap.add_argument("table", nargs="?", default="figures/robustness.csv",
                    help="the map's table (default: %(default)s; make robustness writes it)")
    args = ap.parse_args(argv)
    try:
        table = pd.read_csv(args.table)
    except FileNotFoundError:
        ap.exit(2, f"error: {args.table}: no such file (make robustness writes it)\n")
    print(reading(table), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
