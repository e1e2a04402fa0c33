"""Fig. 7: circle, square and infinity tracked with and without the shield: the paths in
x-y (top, representative seed) and the tracking error against time (bottom, mean +- std
over seeds)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from pipeline.figures import style
from pipeline.summaries import Summary

NAME = "fig07_trajectory"
SHAPES = ("circle", "square", "infinity")


@style.styled
def make(summaries: Mapping[str, Summary], out_dir: str | Path) -> list[Path]:
    """Draw Fig. 7 from the ``trajectory`` summary."""
    summary = style.stage(summaries, "trajectory", NAME)
    if summary is None:
        return []
    fig, axes = style.figure(style.DOUBLE_IN, 4.2, nrows=2, ncols=len(SHAPES))
    for j, shape in enumerate(SHAPES):
        curves = [(f"{shape}/shield", "shield", style.COLORS["shield"]),
                  (f"{shape}/no_shield", "no shield", style.COLORS["no_shield"])]
        style.path_panel(axes[0, j], summary.steps, curves, f"({'abc'[j]}) {shape}")
        style.error_time_panel(axes[1, j], summary.steps, curves)
    style.legend(axes[0, 0], loc="best")
    style.legend(axes[1, 0], loc="upper right")
    return style.save(fig, out_dir, NAME)
