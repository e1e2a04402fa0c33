"""Signed margins of the paper's claims: how far a claim is from its threshold.

A margin is positive when the claim's seed-mean check holds and negative when it fails,
in the claim's own units, so the robustness map can say not only whether a claim holds
under an assumption but by how much. It is read off the per-seed values the claim's
verdict rests on (:class:`pipeline.results.claims.Claim`, ``per_seed``), one kind per
rule of claims.yaml:

* ``margin`` (A beats B, A below a threshold): the mean per-seed margin, in the claim's
  units;
* ``within`` (a number in a band): ``min(mean - lo, hi - mean)``;
* ``exact``: the deterministic margin itself;
* the factor-of-two summary: ``log2 F - max abs(log2 ratio)`` over the rows checked,
  doublings.

A claim that was not checked (its data missing) has a NaN margin; :func:`check` refuses a
table where the sign of a margin and the claim's check differ.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from pipeline.results.claim_checks import FACTOR_METRICS
from pipeline.results.claims import Claim
from pipeline.results.seed_metrics import RMS_FACTOR

NAN = float("nan")


def factor_margin(rows: pd.DataFrame, aside: bool, factor: float = RMS_FACTOR) -> float:
    """``log2 factor`` minus the largest ``abs(log2 ratio)`` of the RMS and maximum rows
    (without the listed deviations when ``aside``)."""
    measured = rows[rows["metric"].str.fullmatch(FACTOR_METRICS)]
    checked = measured[measured["deviation"] == ""] if aside else measured
    doublings = np.abs(np.log2(checked["ratio"].astype(float).to_numpy()))
    doublings = doublings[np.isfinite(doublings)]  # the claim lets a NaN ratio pass too
    if checked.empty or not doublings.size:
        return NAN
    return math.log2(factor) - float(np.max(doublings))


def margin(claim: Claim, rows: pd.DataFrame) -> float:
    """Signed margin of one claim record (positive: its seed-mean check holds)."""
    if claim.counted == "summary":
        return factor_margin(rows, aside=claim.claim.endswith("listed deviations aside"))
    arms = {k: np.asarray(v, dtype=float) for k, v in (claim.per_seed or {}).items()}
    if "margin" in arms:
        return float(np.nanmean(arms["margin"])) if arms["margin"].size else NAN
    if "value" in arms:
        mean = float(np.nanmean(arms["value"]))
        return min(mean - arms["band_low"][0], arms["band_high"][0] - mean)
    if "deterministic" in arms:
        return float(arms["deterministic"][0])
    return NAN


def margins(found: list[Claim], rows: pd.DataFrame) -> list[float]:
    """Margins of claim records, in their order."""
    return [margin(c, rows) for c in found]


def check(claim: pd.Series, passed: pd.Series, margin_: pd.Series) -> None:
    """Raise if a check and the sign of its margin disagree (a NaN margin must fail)."""
    bad = [f"{c!r}: passed={bool(p)}, margin={m:.4g}" for c, p, m in
           zip(claim, passed, margin_, strict=True) if bool(p) != bool(m > 0)]
    if bad:
        raise ValueError("claim checks disagree with their margins (pipeline/results/"
                         "margins.py reads a claim's per-seed values): " + "; ".join(bad))
