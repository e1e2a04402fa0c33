"""Every table, claim and verdict again from the per-seed values alone, in seconds, without
the cache: the re-derivable record of a run.

The tables stage writes ``per_seed.csv`` beside ``results.csv`` (for the default run to
``data/results/``, committed): one line per seed of every reproduced number (``kind=row``) and
of every claim's margin or outcome (``kind=claim``). From it::

    python -m pipeline.results.rederive [data/results/per_seed.csv] [--out DIR]

recomputes the rows (seed means, bootstrap CIs, ratios, verdicts), the claims (seed-mean
checks and verdicts over seeds, readings items 11-15, with claims.yaml's quotes) and the
factor-of-two summary, and writes ``results.csv``, ``claims.csv``, ``results.md`` and
``results.tex`` to ``DIR`` (default ``figures/runs/rederived``). The verdicts and seed-mean
checks come from the same rule as the pipeline's
(:func:`pipeline.results.claim_checks.judge_arms`; tests/test_tables.py compares the two).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd

from pipeline.engine.cache import ROOT
from pipeline.results import claims as claims_mod
from pipeline.results import paper, tables
from pipeline.results.claim_checks import judge_arms
from pipeline.results.one_run import judge_one_run
from pipeline.results.verdict import NO_VERDICT, ClaimVerdict

COLUMNS = ["kind", "experiment", "condition", "metric", "reported", "claim", "counted", "arm",
           "seed", "value"]


def per_seed_table(row_values: pd.DataFrame, found: list[claims_mod.Claim]) -> pd.DataFrame:
    """The long table of a run: ``row_values`` (:func:`pipeline.results.paper.
    per_seed_values`) and each claim record's per-seed margin or arm outcomes (a claim
    without them gets one line with no seed)."""
    out = [row_values.assign(kind="row")]
    lines = []
    for c in found:
        arms = c.per_seed or {}
        for arm, series in arms.items():
            lines += [{"claim": c.claim, "counted": c.counted, "arm": arm, "seed": int(s),
                       "value": float(v)} for s, v in series.items()]
        if not any(len(series) for series in arms.values()):
            lines.append({"claim": c.claim, "counted": c.counted, "arm": "", "seed": math.nan,
                          "value": math.nan})
    out.append(pd.DataFrame(lines).assign(kind="claim"))
    return pd.concat(out, ignore_index=True).reindex(columns=COLUMNS)


def _claim(name: str, counted: str, group: pd.DataFrame,
           sources: dict[str, claims_mod.Statement]) -> claims_mod.Claim:
    arms = {a: g["value"].to_numpy(dtype=float) for a, g in group.groupby("arm", sort=False)
            if a}
    source = sources[name].fields if name in sources else None
    if name in sources and counted != "summary":  # claims.yaml says how it is counted
        counted = sources[name].counted
    if not arms:
        return claims_mod.Claim(name, False, "not checked (no per-seed values)",
                                ClaimVerdict(NO_VERDICT), counted, source=source)
    passed, judged = judge_arms(arms)
    return claims_mod.Claim(name, passed, f"rederived from {sum(map(len, arms.values()))} "
                            "per-seed values", claims_mod.withheld(judged, counted, source),
                            counted,
                            per_seed={a: pd.Series(v) for a, v in arms.items()}, source=source)


def rederive(per_seed: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(rows, claims)`` from a per-seed table (:func:`per_seed_table`) and the
    committed claims.yaml (its quotes and sections)."""
    row_part = per_seed[per_seed["kind"] == "row"][paper.PER_SEED_COLUMNS]
    rows = paper.rows_from_per_seed(row_part.astype({"seed": int}))
    claim_part = per_seed[per_seed["kind"] == "claim"]
    sources = {s.claim: s for s in claims_mod.load_statements()}
    found = []
    for (name, counted), group in claim_part.groupby(["claim", "counted"], sort=False):
        if counted != "summary":  # the factor-of-two rows are recomputed from the rows
            found.append(_claim(name, counted, group.fillna({"arm": ""}), sources))
    found += claims_mod.factor_claims(rows)
    return judge_one_run(rows, claims_mod.claims_frame(found), per_seed)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m pipeline.results.rederive",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("per_seed", nargs="?", default=str(ROOT / "data" / "results" / "per_seed.csv"))
    ap.add_argument("--out", default=str(ROOT / "figures" / "runs" / "rederived"))
    args = ap.parse_args(argv)
    # this host's measured-compute lines, where a run here wrote them (pipeline.results.tables)
    host = Path(args.per_seed).with_name(tables.HOST_PER_SEED)
    table = pd.concat([pd.read_csv(f, keep_default_na=True,
                                   dtype={"claim": str, "arm": str, "counted": str})
                       for f in (Path(args.per_seed), host) if f == Path(args.per_seed)
                       or f.exists()], ignore_index=True)
    table[["claim", "arm", "counted"]] = table[["claim", "arm", "counted"]].fillna("")
    rows, claims = rederive(table)
    written = tables.write_tables(rows, claims, Path(args.out), seeds=table)
    counted = claims[claims["counted"] == "claim"]["verdict"].value_counts()
    print(f"{len(rows)} rows, {len(claims)} claims from {args.per_seed}: "
          + ", ".join(f"{n} {v}" for v, n in counted.items()))
    for path in written:
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
