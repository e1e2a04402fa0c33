"""Fig. 12: the nitinol robot under a 10 g payload tracking a circle and a square,
MADQN against KMOC (same layout as Fig. 9)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from pipeline.figures import style
from pipeline.figures.fig09_payload_trajectory import draw_versus_kmoc
from pipeline.summaries import Summary

NAME = "fig12_nitinol"


@style.styled
def make(summaries: Mapping[str, Summary], out_dir: str | Path) -> list[Path]:
    """Draw Fig. 12 from the ``nitinol`` summary."""
    summary = style.stage(summaries, "nitinol", NAME)
    if summary is None:
        return []
    return draw_versus_kmoc(summary, out_dir, NAME, ", nitinol")
