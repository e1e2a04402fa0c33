"""The report page, ``index.html``: the reproduction on one self-contained page.

It runs after the figures stage, whose entry holds every figure and the results tables
(the figures stage writes the tables too): it publishes those files to the run's output
directory as the figures stage does (``figures/`` for the default configuration,
``figures/runs/<profile>-<hash>/`` otherwise) and writes ``index.html`` beside them, built
from the written tables, the deviations, the robustness map of ``figures.out_dir`` (a
separate run) and the provenance of the run (:mod:`pipeline.results.report_io`,
:mod:`pipeline.results.report`). The page is written when publishing, not cached, so it
always shows the current robustness map and commit. ``stage=all`` writes it too.
"""

from __future__ import annotations

from pathlib import Path

from pipeline.engine.context import StageContext
from pipeline.results.publish import CONFIG

__all__ = ["CONFIG", "compute", "publish", "upstream"]


def upstream(cfg) -> list[str]:
    return ["figures"]


def compute(ctx: StageContext) -> dict:
    return {"files": [], "figures_key": ctx.upstream["figures"].key}


def publish(entry, cfg) -> list[Path]:
    """The figures entry's files, stamped, then the page beside them."""
    from pipeline.engine.cache import Cache
    from pipeline.results.report_io import publish_with_report

    figures = Cache(cfg.cache.dir).lookup("figures", entry.manifest["meta"]["figures_key"])
    if figures is None:
        raise FileNotFoundError(f"the figures entry {entry.manifest['meta']['figures_key']} "
                                f"is not in {cfg.cache.dir}: rerun with cache.force=true")
    return publish_with_report(figures, cfg)
