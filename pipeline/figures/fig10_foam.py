"""Fig. 10: tracking against the egg-crate foam. (a) final error of each point-tracking
trial at the three targets, with and without the shield (mean +- std over seeds);
(b) the two straight lines y = 10 and y = 12 mm tracked by shielded MADQN, unshielded
MADQN and KMOC (representative seed)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from pipeline.figures import style
from pipeline.summaries import Summary

NAME = "fig10_foam"
LINE_CURVES = (("madqn_shield", "MADQN (shield)"), ("madqn_no_shield", "MADQN (no shield)"),
               ("kmoc", "KMOC"))


def point_targets(episodes: pd.DataFrame) -> list[str]:
    """Point targets (``"0,8"``, ...) in order of first appearance."""
    points = episodes["condition"][episodes["condition"].str.startswith("point/")]
    return list(dict.fromkeys(c.split("/")[1] for c in points))


def line_names(steps: pd.DataFrame) -> list[str]:
    """Line names (``"y10"``, ...) in order of first appearance."""
    lines = steps["condition"][steps["condition"].str.startswith("line/")]
    return list(dict.fromkeys(c.split("/")[1] for c in lines))


@style.styled
def make(summaries: Mapping[str, Summary], out_dir: str | Path) -> list[Path]:
    """Draw Fig. 10 from the ``foam`` summary."""
    summary = style.stage(summaries, "foam", NAME)
    if summary is None:
        return []
    targets, lines = point_targets(summary.episodes), line_names(summary.steps)
    ncols = max(len(targets), len(lines), 1)
    fig, axes = style.figure(style.DOUBLE_IN, 4.4, nrows=2, ncols=ncols)
    for j, target in enumerate(targets):
        ax = axes[0, j]
        for key, label in (("shield", "shield"), ("no_shield", "no shield")):
            eps = summary.episodes[summary.episodes["condition"] == f"point/{target}/{key}"]
            if not eps.empty:
                style.seed_band(ax, eps.assign(trial=eps["episode"] + 1), "trial",
                                "final_error_mm", label, style.COLORS[key])
        ax.set(title=f"(a) target ({target}) mm", xlabel="trial", ylabel="final error (mm)")
        style.integer_x(ax)
    for j, line in enumerate(lines):
        curves = [(f"line/{line}/{key}", label, style.COLORS[key]) for key, label in LINE_CURVES]
        style.path_panel(axes[1, j], summary.steps, curves, f"(b) line {line}")
        axes[1, j].set_aspect("auto")
    for ax in [*axes[0, len(targets):], *axes[1, len(lines):]]:
        ax.set_axis_off()
    style.legend(axes[0, 0], loc="upper right")
    style.legend(axes[1, 0], loc="best")
    return style.save(fig, out_dir, NAME)
