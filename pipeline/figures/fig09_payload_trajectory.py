"""Fig. 9: circle and square under a 30 g payload, MADQN against KMOC: paths in x-y
(top, representative seed) and error against time (bottom, mean +- std over seeds)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from pipeline.figures import style
from pipeline.summaries import Summary

NAME = "fig09_payload_trajectory"
SHAPES = ("circle", "square")


def draw_versus_kmoc(summary: Summary, out_dir: str | Path, name: str, suffix: str) -> list[Path]:
    """Two columns (circle, square): MADQN and KMOC paths over the target, and errors."""
    fig, axes = style.figure(style.DOUBLE_IN, 4.2, nrows=2, ncols=len(SHAPES))
    for j, shape in enumerate(SHAPES):
        curves = [(f"{shape}/madqn", "MADQN (shield)", style.COLORS["madqn"]),
                  (f"{shape}/kmoc", "KMOC", style.COLORS["kmoc"])]
        style.path_panel(axes[0, j], summary.steps, curves, f"({'ab'[j]}) {shape}{suffix}")
        style.error_time_panel(axes[1, j], summary.steps, curves)
    style.legend(axes[0, 0], loc="best")
    style.legend(axes[1, 0], loc="upper right")
    return style.save(fig, out_dir, name)


@style.styled
def make(summaries: Mapping[str, Summary], out_dir: str | Path) -> list[Path]:
    """Draw Fig. 9 from the trajectory conditions of the ``payload`` summary."""
    summary = style.stage(summaries, "payload", NAME)
    if summary is None:
        return []
    return draw_versus_kmoc(summary, out_dir, NAME, ", 30 g")
