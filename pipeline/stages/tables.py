"""The results tables alone (results.csv, .md, .tex), from the data stages' summaries."""

from __future__ import annotations

from pathlib import Path

from pipeline.engine.context import StageContext
from pipeline.results import publish as outputs
from pipeline.results.publish import CONFIG, key_extra, publish, upstream

__all__ = ["CONFIG", "compute", "key_extra", "publish", "upstream"]


def compute(ctx: StageContext) -> dict:
    made = outputs.tables(ctx, outputs.load(ctx))
    return {"files": sorted(Path(p).name for p in made)}
