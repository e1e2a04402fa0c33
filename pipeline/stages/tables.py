"""The results tables alone (results.csv, .md, .tex), from the data stages' summaries."""

from __future__ import annotations

from pathlib import Path

from pipeline.stages import figures as _figures
from pipeline.stages.common import StageContext

CONFIG = _figures.CONFIG
upstream = _figures.upstream
key_extra = _figures.key_extra
publish = _figures.publish


def compute(ctx: StageContext) -> dict:
    made = _figures.tables(ctx, _figures.load(ctx))
    return {"files": sorted(Path(p).name for p in made)}
