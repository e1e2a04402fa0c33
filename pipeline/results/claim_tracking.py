"""The measures of the tracking statements (Sections IV-C to IV-G; docs/readings.md items
12, 15, 16, 17 and 18): a controller or condition against another, or against a threshold,
per seed."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.results.claim_outcome import (
    Outcome,
    Summaries,
    episodes_of,
    fmt_mean,
    margin_outcome,
    missing,
    per_seed,
    relative_outcome,
    within_outcome,
)
from pipeline.results.paper import _contact_max
from pipeline.results.seed_metrics import (
    SUCCESS_BELOW_MM,
    early_minus_late_per_seed,
    error_slope_per_seed,
    paired_ratio,
    reversals_per_step_per_seed,
    select,
    success_rise_per_seed,
    tip_jerk_rms_per_seed,
    track,
    window_rms_per_seed,
)
from pipeline.results.stage_frames import Summary
from pipeline.results.verdict import paired_margin


def less(summaries: Summaries, rows, stage: str, metric: str, better: str, worse: str) -> Outcome:
    """``better`` has the lower ``metric`` (paired per seed)."""
    a, b = (per_seed(summaries, stage, metric, c) for c in (better, worse))
    detail = f"{metric} {better} vs {worse}: {fmt_mean(a)} vs {fmt_mean(b)} mm"
    if a is None or b is None:
        return Outcome(False, f"not checked: {detail}")
    return relative_outcome(detail, a, b)


def below(summaries: Summaries, rows, stage: str, metric: str, condition: str,
          threshold_mm: float) -> Outcome:
    value = per_seed(summaries, stage, metric, condition)
    detail = f"{metric} {condition}: {fmt_mean(value)} vs {threshold_mm:g} mm"
    if value is None:
        return Outcome(False, f"not checked: {detail}")
    return margin_outcome(detail, paired_margin(value, threshold_mm))


SHIELDED_STAGES = ("trajectory", "payload", "foam", "collision", "nitinol")


def submillimetre(summaries: Summaries, rows, threshold_mm: float) -> Outcome:
    """Each seed's largest RMS over every shielded MADQN condition below the threshold
    (readings item 17): the tracked path where there is one, else the point episodes."""
    found = {}
    for stage in SHIELDED_STAGES:
        summary = summaries.get(stage)
        if summary is None:
            continue
        eps = summary.episodes
        shielded = eps[(eps["controller"] == "madqn") & eps["shield"].astype(bool)]
        for condition in sorted(shielded["condition"].unique()):
            metric = "track_rms" if len(track(select(summary.steps, condition))) else "point_rms"
            found[f"{stage} {condition}"] = per_seed(summaries, stage, metric, condition)
    found = {k: v for k, v in found.items() if v is not None}
    if not found:
        return missing("every shielded condition")
    table = pd.DataFrame(found)  # seed x condition
    worst = table.idxmax(axis=1)
    largest = table.max(axis=1)
    names = ", ".join(sorted(set(worst)))
    return margin_outcome(f"{len(found)} conditions, each seed's largest (over {names}): "
                          f"seed mean {largest.mean():.3g} mm",
                          paired_margin(largest, threshold_mm))


def success_rises(summaries: Summaries, rows, stage: str, condition: str,
                  threshold_mm: float = SUCCESS_BELOW_MM) -> Outcome:
    """The success rate (episode error under ``threshold_mm``) of the second half of the
    episodes above that of the first half, per seed (readings item 18)."""
    eps = episodes_of(summaries, stage, condition)
    if eps is None:
        return missing(f"{stage} {condition}")
    rise = success_rise_per_seed(eps, threshold_mm).dropna()
    if rise.empty:
        return missing(f"two episodes of {condition}")
    return margin_outcome(f"success rate (< {threshold_mm:g} mm), second half minus first: "
                          f"{rise.mean():.3g}", rise)


def babbling(summaries: Summaries, rows, stage: str, better: str, worse: str,
             first_steps: int) -> Outcome:
    """``better`` reverses its cable steps less often over the first ``first_steps`` steps
    of its run than ``worse`` (readings item 18), paired per seed."""
    summary = summaries.get(stage)
    if summary is None:
        return missing(stage)
    a, b = (reversals_per_step_per_seed(select(summary.steps, c), first_steps).dropna()
            for c in (better, worse))
    if a.empty or b.empty:
        return missing(f"{stage} {better} or {worse}")
    return margin_outcome(f"sign reversals per step over the first {first_steps} steps: "
                          f"{better} {a.mean():.3g}, {worse} {b.mean():.3g}",
                          paired_margin(a, b))


def improves(summaries: Summaries, rows, stage: str, condition: str, episodes: int) -> Outcome:
    eps = episodes_of(summaries, stage, condition)
    if eps is None:
        return missing(f"{stage} {condition}")
    drop = early_minus_late_per_seed(eps, episodes).dropna()
    if drop.empty:
        return missing(f"{2 * episodes} episodes of {condition}")
    return margin_outcome(f"episode error, first {episodes} minus last {episodes}: "
                          f"{drop.mean():.3g} mm", drop)


def declines(summaries: Summaries, rows, stage: str, condition: str) -> Outcome:
    eps = episodes_of(summaries, stage, condition)
    if eps is None:
        return missing(f"{stage} {condition}")
    slope = error_slope_per_seed(eps).dropna()
    return margin_outcome(f"slope of the episode error over the repeats: {slope.mean():.3g} "
                          "mm per repeat", -slope)


def larger_advantage(summaries: Summaries, rows, shape: str, scale: str,
                     kmoc: str = "kmoc") -> Outcome:
    """MADQN's advantage over KMOC (its reading ``kmoc``, readings item 16) on the nitinol
    tube minus on the nylon robot at 30 g."""
    adv = {}
    for stage in ("nitinol", "payload"):
        m, k = (per_seed(summaries, stage, "track_rms", f"{shape}/{c}") for c in ("madqn", kmoc))
        if m is None or k is None:
            return missing(f"{stage} {shape}")
        adv[stage] = (np.log(paired_ratio(k, m)) if scale == "log"
                      else paired_margin(m, k))
    unit = "log KMOC/MADQN" if scale == "log" else "KMOC - MADQN, mm"
    return margin_outcome(f"advantage ({unit}): nitinol {adv['nitinol'].mean():.3g}, nylon "
                          f"{adv['payload'].mean():.3g}",
                          paired_margin(adv["payload"], adv["nitinol"]))


# ---------------------------------------------------------------- collision
def contact_window(summaries: Summaries, contact: int) -> tuple[Summary, list] | None:
    summary = summaries.get("collision")
    windows = [] if summary is None else summary.meta.get("rod_contacts_s", [])
    return (summary, windows[int(contact) - 1]) if len(windows) >= int(contact) else None


def contact(summaries: Summaries, rows, contact: int, threshold_mm: float) -> Outcome:
    found = contact_window(summaries, contact)
    if found is None:
        return missing(f"rod contact {contact}")
    peak = _contact_max(found[0], int(contact))
    return margin_outcome(f"seed-mean max error {peak.mean():.3g} mm",
                          paired_margin(peak, threshold_mm))


def recovers(summaries: Summaries, rows, contact: int, after_s: float) -> Outcome:
    found = contact_window(summaries, contact)
    if found is None:
        return missing(f"rod contact {contact}")
    summary, (start_s, duration_s) = found
    steps = select(summary.steps, "circle/rod")
    during = window_rms_per_seed(steps, start_s, duration_s)
    end_s = start_s + duration_s
    after = window_rms_per_seed(steps[steps["t_s"] > end_s], end_s, after_s)
    if after.empty or steps["t_s"].max() < end_s + after_s - 0.5:  # the sampling grid
        return missing(f"{after_s:g} s of tracking after contact {contact}")
    return margin_outcome(f"RMS during the contact {during.mean():.3g} mm, after "
                          f"{after.mean():.3g} mm", paired_margin(after, during))




def steady(summaries: Summaries, rows, stage: str, condition: str,
           band_mm: list[float]) -> Outcome:
    """The episode error neither rises nor falls over the repeats (readings item 15):
    per seed the least-squares slope times the repeats less one, mm, within ``band_mm``."""
    eps = episodes_of(summaries, stage, condition)
    if eps is None:
        return missing(f"{stage} {condition}")
    spans = eps.groupby("seed")["episode"].count() - 1
    drift = (error_slope_per_seed(eps) * spans).dropna()
    if drift.empty:
        return missing(f"two episodes of {condition}")
    return within_outcome(f"drift of the episode error over the repeats {drift.mean():.3g} mm "
                          f"(slope x {int(spans.max())}) against {band_mm[0]:g}-{band_mm[1]:g}",
                          drift, band_mm)


def smoother(summaries: Summaries, rows, stage: str, better: str, worse: str) -> Outcome:
    """``better`` moves the tip more smoothly over the tracked path: the RMS of the tip's
    second difference, ``worse`` minus ``better`` per seed (readings item 15)."""
    summary = summaries.get(stage)
    if summary is None:
        return missing(stage)
    a, b = (tip_jerk_rms_per_seed(select(summary.steps, c)).dropna() for c in (better, worse))
    if a.empty or b.empty:
        return missing(f"{stage} {better} or {worse}")
    return margin_outcome(f"tip second-difference RMS: {better} {a.mean():.3g} mm, {worse} "
                          f"{b.mean():.3g} mm", paired_margin(a, b))


PATH_STAGES = ("trajectory", "payload", "foam", "collision", "nitinol")


def every_path(summaries: Summaries, rows, factor: float) -> Outcome:
    """Each seed's policy tracks every path (readings item 15): per seed, ``log factor``
    minus the log of its largest ratio of RMS on a MADQN path to the median seed's."""
    found = {}
    for stage in PATH_STAGES:
        summary = summaries.get(stage)
        if summary is None:
            continue
        eps = summary.episodes
        for condition in sorted(eps.loc[eps["controller"] == "madqn", "condition"].unique()):
            if len(track(select(summary.steps, condition))):
                found[f"{stage} {condition}"] = per_seed(summaries, stage, "track_rms",
                                                         condition)
    found = {k: v for k, v in found.items() if v is not None}
    if not found:
        return missing("a tracked MADQN path")
    table = pd.DataFrame(found)  # seed x path, mm
    ratio = table / table.median(axis=0)
    worst = ratio.max(axis=1)
    where = ratio.idxmax(axis=1)
    detail = (f"{len(found)} paths; each seed's largest RMS over the median seed's: "
              + ", ".join(f"seed {s} {worst[s]:.3g} ({where[s]})" for s in worst.index))
    return margin_outcome(detail, np.log(factor) - np.log(worst))
