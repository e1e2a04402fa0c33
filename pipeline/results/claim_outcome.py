"""What a claim's check returns and how it is judged (data/paper/claims.yaml, docs/readings.md
items 12, 13, 15 and 16-19): :class:`Outcome`, the rule over its per-seed arms
(:func:`judge_arms`, shared by the pipeline and :mod:`pipeline.results.rederive`), and the
per-seed metric lookups the checks of :mod:`pipeline.results.claim_checks` share.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import NamedTuple

import numpy as np
import pandas as pd

from pipeline.results.seed_metrics import (
    point_max_per_seed,
    point_rms_per_seed,
    select,
    track_max_per_seed,
    track_rms_per_seed,
)
from pipeline.results.stage_frames import Summary
from pipeline.results.verdict import (
    NO_VERDICT,
    ClaimVerdict,
    judge_exact,
    judge_margin,
    judge_within,
    paired_margin,
)

Summaries = Mapping[str, Summary]


class Outcome(NamedTuple):
    """What a check found: ``passed`` (seed means), ``detail``, ``judged`` (over seeds) and
    ``per_seed`` (arm name -> values by seed; see :func:`judge_arms`)."""

    passed: bool
    detail: str
    judged: ClaimVerdict = ClaimVerdict(NO_VERDICT)
    per_seed: dict[str, pd.Series] | None = None


def missing(what: str) -> Outcome:
    """A check whose data is absent: not passed, and it says what is missing."""
    return Outcome(False, f"not checked: {what} missing")


def judge_arms(arms: Mapping[str, np.ndarray]) -> tuple[bool, ClaimVerdict]:
    """``(passed, verdict)`` from a claim's per-seed arms, by the arms it has: ``margin``
    (rule margin), ``value`` with ``band_low`` and ``band_high`` (within),
    ``deterministic`` (exact). The pipeline and rederive share it."""
    if "margin" in arms:  # with a ``relative`` arm beside it, see :func:`significance`
        m = np.asarray(arms["margin"], dtype=float)
        return bool(np.nanmean(m) > 0) if m.size else False, judge_margin(m)
    if "value" in arms:
        x, lo, hi = (np.asarray(arms[k], dtype=float) for k in ("value", "band_low", "band_high"))
        return bool(lo[0] <= np.nanmean(x) <= hi[0]), judge_within(x, lo[0], hi[0])
    if "deterministic" in arms:
        m = float(np.asarray(arms["deterministic"], dtype=float)[0])
        return bool(m > 0), judge_exact(m)
    return False, ClaimVerdict(NO_VERDICT)


def significance(arms: Mapping[str, np.ndarray], smallest: float | None) -> ClaimVerdict:
    """Whether a "significantly" holds: the per-seed relative margin (``relative``) against
    the smallest relative effect the wording implies (readings item 12); no verdict where
    the statement does not say it or the claim has no relative margin."""
    if smallest is None or "relative" not in arms:
        return ClaimVerdict(NO_VERDICT)
    return judge_margin(np.asarray(arms["relative"], dtype=float) - float(smallest))


def outcome(detail: str, arms: dict[str, pd.Series]) -> Outcome:
    """An outcome judged by :func:`judge_arms` on its per-seed ``arms``."""
    passed, judged = judge_arms({k: v.to_numpy(dtype=float) for k, v in arms.items()})
    return Outcome(passed, detail, judged, arms)


def margin_outcome(detail: str, margin: pd.Series) -> Outcome:
    """Rule ``margin``: the per-seed margin (positive: the claim's direction)."""
    return outcome(detail, {"margin": margin})


def within_outcome(detail: str, values: pd.Series, band: list[float]) -> Outcome:
    """Rule ``within``: the per-seed values against the band ``[lo, hi]``."""
    return outcome(detail, {"value": values.dropna(), "band_low": pd.Series([band[0]], [-1]),
                            "band_high": pd.Series([band[1]], [-1])})


def episodes_of(summaries: Summaries, stage: str, condition: str) -> pd.DataFrame | None:
    """One condition's episodes of a stage, None when stage or condition is absent."""
    summary = summaries.get(stage)
    if summary is None:
        return None
    eps = select(summary.episodes, condition)
    return eps if len(eps) else None


METRICS: dict[str, Callable[[Summary, str], pd.Series]] = {
    "track_rms": lambda s, c: track_rms_per_seed(select(s.steps, c)),
    "track_max": lambda s, c: track_max_per_seed(select(s.steps, c)),
    "point_rms": lambda s, c: point_rms_per_seed(select(s.episodes, c)),
    "point_max": lambda s, c: point_max_per_seed(select(s.episodes, c)),
}


def per_seed(summaries: Summaries, stage: str, metric: str, condition: str) -> pd.Series | None:
    """``METRICS[metric]`` of one condition per seed, None when stage or condition is absent."""
    summary = summaries.get(stage)
    if summary is None:
        return None
    values = METRICS[metric](summary, condition).dropna()
    return values if len(values) else None


def fmt_mean(x: pd.Series | None) -> str:
    """The seed mean in three digits, or 'missing'."""
    return "missing" if x is None else f"{float(np.mean(x)):.3g}"




def relative_outcome(detail: str, better: pd.Series, worse: pd.Series) -> Outcome:
    """``worse - better`` per seed, with the ``relative`` arm ``(worse - better) / worse``
    that a "significantly" is judged on (readings item 12)."""
    margin = paired_margin(better, worse)
    out = margin_outcome(detail, margin)
    out.per_seed["relative"] = margin / worse[margin.index]
    return out
