"""One robot, one run: verdicts with the run-to-run spread borrowed from the twin
(docs/readings.md item 20).

A run with one seed (a lab's robot, ``source=recorded``) has no interval of its own, so
items 11 and 12 give it ``-``. Here a number ``x`` with a reported ``r`` is judged by
``log(x / r) +/- t(0.975, n - 1) s``, ``s`` the per-seed standard deviation of ``log x``
over the twin's default run's ``n`` seeds (``data/results/per_seed.csv``); a claim by its
one margin ``m +/- t s`` with ``s`` that of the twin's per-seed margins. Every verdict so
made carries :data:`BASIS` in the column ``basis``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
from scipy import stats

from pipeline.engine.cache import ROOT
from pipeline.results.paper import NO_VERDICT_ROWS
from pipeline.results.verdict import (
    LEVEL,
    NO_VERDICT,
    ClaimVerdict,
    RatioVerdict,
    band_verdict,
    within_verdict,
)

BASIS = "one run, spread from the twin"
TWIN_PER_SEED = ROOT / "data" / "results" / "per_seed.csv"
ROW_KEY = ["experiment", "condition", "metric"]
CLAIM_KEY = ["claim", "counted", "arm"]


class Spread(NamedTuple):
    """The twin's run-to-run standard deviation ``s`` of a quantity over ``n`` seeds."""

    s: float
    n: int

    def half_width(self, level: float = LEVEL) -> float:
        """``t(0.5 + level / 2, n - 1) s``: the half-width of one run's interval."""
        return float(stats.t.ppf(0.5 + level / 2, self.n - 1)) * self.s


def spread_of(values: np.ndarray) -> Spread | None:
    """The sample standard deviation (``n - 1``) of the finite ``values``; None under 2."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    return Spread(float(x.std(ddof=1)), int(x.size)) if x.size >= 2 else None


def log_spread_of(values: np.ndarray) -> Spread | None:
    """:func:`spread_of` of ``log x``; None unless every finite value is positive."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    return spread_of(np.log(x)) if x.size and np.all(x > 0) else None


def one_run_ratio(x: float, reported: float, spread: Spread) -> RatioVerdict:
    """One run ``x`` against ``reported``: the ratio interval ``exp(log(x / r) +/- t s)``
    judged by item 11's bands; ``reported_in_pi``: ``|log(x / r)| <= t s sqrt(2)``."""
    if not (x > 0 and reported > 0):
        return RatioVerdict(NO_VERDICT, math.nan, math.nan, None)
    centre, half = math.log(x / reported), spread.half_width()
    low, high = math.exp(centre - half), math.exp(centre + half)
    return RatioVerdict(band_verdict(low, high), low, high, abs(centre) <= half * math.sqrt(2))


def one_run_margin(margin: float, spread: Spread) -> ClaimVerdict:
    """One run's margin ``m`` (positive: the claim's direction): ``m +/- t s`` above 0
    holds, below 0 contradicts, else inconclusive."""
    half = spread.half_width()
    low, high = margin - half, margin + half
    verdict = "holds" if low > 0 else "contradicted" if high < 0 else "inconclusive"
    return ClaimVerdict(verdict, float(margin), low, high, 1)


def one_run_within(value: float, band_low: float, band_high: float,
                   spread: Spread) -> ClaimVerdict:
    """One run's value against the band ``[band_low, band_high]`` (rule ``within``)."""
    half = spread.half_width()
    low, high = value - half, value + half
    return ClaimVerdict(within_verdict(low, high, band_low, band_high), float(value), low,
                        high, 1)


def load_twin(path: Path = TWIN_PER_SEED) -> pd.DataFrame | None:
    """The twin's committed per-seed table (None if there is none)."""
    if not Path(path).exists():
        return None
    table = pd.read_csv(path, dtype={"claim": str, "arm": str, "counted": str})
    table[CLAIM_KEY] = table[CLAIM_KEY].fillna("")
    return table


def _values(table: pd.DataFrame, kind: str, key: list[str]) -> dict[tuple, np.ndarray]:
    part = table[table["kind"] == kind].copy()
    part[key] = part[key].fillna("").astype(str)
    return {tuple(k): g["value"].to_numpy(dtype=float) for k, g in part.groupby(key, sort=False)}


def _judge_row(row: pd.Series, values: np.ndarray, twin: dict) -> RatioVerdict | None:
    spread = log_spread_of(twin.get(tuple(str(row[k]) for k in ROW_KEY), np.array([])))
    x = values[np.isfinite(values)]
    if spread is None or x.size != 1 or not float(row["reported"]) > 0:
        return None
    return one_run_ratio(float(x[0]), float(row["reported"]), spread)


def _judge_claim(claim: pd.Series, arms: dict[str, np.ndarray],
                 twin: dict) -> ClaimVerdict | None:
    def twin_spread(arm: str) -> Spread | None:
        return spread_of(twin.get((str(claim["claim"]), str(claim["counted"]), arm),
                                  np.array([])))

    one = {a: v[np.isfinite(v)] for a, v in arms.items()}
    if "margin" in one and one["margin"].size == 1 and (s := twin_spread("margin")):
        return one_run_margin(float(one["margin"][0]), s)
    if ("value" in one and one["value"].size == 1 and {"band_low", "band_high"} <= set(one)
            and (s := twin_spread("value"))):
        return one_run_within(float(one["value"][0]), float(one["band_low"][0]),
                              float(one["band_high"][0]), s)
    return None


def judge_one_run(rows: pd.DataFrame, claims: pd.DataFrame, per_seed: pd.DataFrame,
                  twin: pd.DataFrame | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(rows, claims)`` with a ``basis`` column; each row or claim without a verdict
    that has one value of its own (``per_seed``, :func:`pipeline.results.rederive.
    per_seed_table`) and a twin spread (``twin``, default :func:`load_twin`) judged by
    item 20 and labelled :data:`BASIS`; a row that takes no verdict in any mode
    (:data:`pipeline.results.paper.NO_VERDICT_ROWS`) and a claim counted ``no_verdict``
    keep ``-``."""
    rows, claims = rows.assign(basis=""), claims.assign(basis="")
    if twin is None:
        twin = load_twin()
    if twin is None or per_seed.empty:
        return rows, claims
    own_rows, twin_rows = _values(per_seed, "row", ROW_KEY), _values(twin, "row", ROW_KEY)
    # a row that takes no verdict (NO_VERDICT_ROWS) has none however many seeds it has
    judgeable = ~pd.Series([(e, m) in NO_VERDICT_ROWS for e, m in
                            zip(rows["experiment"], rows["metric"], strict=True)], rows.index,
                           dtype=bool)
    for i, row in rows[(rows["verdict"] == NO_VERDICT) & (rows["n_seeds"] == 1)
                       & judgeable].iterrows():
        judged = _judge_row(row, own_rows.get(tuple(str(row[k]) for k in ROW_KEY),
                                              np.array([])), twin_rows)
        if judged is not None:
            rows.loc[i, ["verdict", "ratio_low", "ratio_high", "basis"]] = [
                judged.verdict, judged.ratio_low, judged.ratio_high, BASIS]
            rows.at[i, "reported_in_pi"] = judged.reported_in_pi
    own, twin_claims = _values(per_seed, "claim", CLAIM_KEY), _values(twin, "claim", CLAIM_KEY)
    unjudged = claims["claim"][claims["counted"] == "no_verdict"]  # and their readings
    judgeable = ~(claims["claim"].isin(unjudged) | claims["reading_of"].isin(unjudged))
    for i, claim in claims[(claims["verdict"] == NO_VERDICT) & (claims["n_seeds"] == 1)
                           & judgeable].iterrows():
        arms = {k[2]: v for k, v in own.items()
                if k[:2] == (str(claim["claim"]), str(claim["counted"]))}
        judged = _judge_claim(claim, arms, twin_claims)
        if judged is not None:
            claims.loc[i, ["verdict", "effect", "margin_low", "margin_high", "basis"]] = [
                judged.verdict, judged.effect, judged.low, judged.high, BASIS]
    return rows, claims


def headline_note(rows: pd.DataFrame, claims: pd.DataFrame) -> str:
    """The sentence the results say of item 20's verdicts ('' when there are none)."""
    if "basis" not in rows or "basis" not in claims:
        return ""
    n_rows = int((rows["basis"] == BASIS).sum())
    counted = claims[claims["counted"] == "claim"]
    n_claims = int((counted["basis"] == BASIS).sum())
    if not n_rows and not n_claims:
        return ""
    return (f"One run: {n_claims} of the {len(counted)} statements and {n_rows} of the "
            f"{len(rows)} reported numbers are judged on this run alone, with the "
            f"run-to-run spread of the twin's default seeds (labelled \"{BASIS}\"; "
            "docs/readings.md item 20).")
