"""The paper's figures (Figs. 5-12) and two extra figures. Each is a module with
``NAME``, ``STAGE`` (the summary it reads; None: all of them), ``draw(summary) -> Figure``
and ``make(summaries, out_dir) -> list[Path]``; figures only read stage summaries."""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from types import ModuleType

from matplotlib.figure import Figure

from pipeline.figures import (
    fig04_rewards,
    fig06_hw_training,
    fig07_trajectory,
    fig08_payload_point,
    fig09_payload_trajectory,
    fig10_foam,
    fig11_collision,
    fig12_nitinol,
    fig_jacobian,
    fig_reproduced_vs_reported,
    fig_shield_sensitivity,
    fig_step_response,
    style,
)
from pipeline.results.stage_frames import Summary

FIGURES: dict[str, ModuleType] = {m.NAME: m for m in (
    fig04_rewards, fig06_hw_training, fig07_trajectory, fig08_payload_point,
    fig09_payload_trajectory, fig10_foam, fig11_collision, fig12_nitinol,
    fig_shield_sensitivity, fig_jacobian, fig_step_response, fig_reproduced_vs_reported)}


# drawing seconds at the paper's sizes (one process, a 2-core machine, PNG and PDF); they
# only order the parallel drawing, slowest first, and change no file
COST: dict[str, float] = {
    "fig_reproduced_vs_reported": 4.6, "fig10_foam": 4.0, "fig07_trajectory": 3.9,
    "fig12_nitinol": 3.1, "fig09_payload_trajectory": 2.6, "fig11_collision": 2.4,
    "fig06_hw_training": 2.3, "fig04_rewards": 2.0, "fig08_payload_point": 1.8,
    "fig_jacobian": 1.6, "fig_shield_sensitivity": 1.1, "fig_step_response": 1.0}


def make_all(summaries: Mapping[str, Summary], out_dir: str | Path, jobs: int = 1,
             meanwhile: Callable[[], list[Path]] | None = None) -> list[Path]:
    """Draw every figure whose stages are present; return the files written.

    ``jobs > 1`` draws them in that many spawned processes, each figure sent only the
    summaries it reads; the files are byte for byte those drawn in a row (a test compares
    them). ``meanwhile`` (returning more files, e.g. the tables) runs in this process
    while the figures draw, and its files follow theirs.
    """
    present = [m for m in FIGURES.values() if m.STAGE is None or m.STAGE in summaries]
    absent = [m for m in FIGURES.values() if m not in present]
    made = [path for module in absent for path in module.make(summaries, out_dir)]  # logs
    if jobs <= 1:
        made += [path for module in present for path in module.make(summaries, out_dir)]
        return made + (meanwhile() if meanwhile else [])
    with ProcessPoolExecutor(jobs, mp_context=mp.get_context("spawn")) as pool:
        futures = [pool.submit(_make, m.NAME, _inputs(m, summaries), out_dir)
                   for m in sorted(present, key=lambda m: -COST.get(m.NAME, 1.0))]
        more = meanwhile() if meanwhile else []
        return made + [path for f in futures for path in f.result()] + more


def _inputs(module: ModuleType, summaries: Mapping[str, Summary]) -> dict[str, Summary]:
    """The summaries ``module`` reads (all of them for a figure of every stage)."""
    return dict(summaries) if module.STAGE is None else {module.STAGE: summaries[module.STAGE]}


def _make(name: str, summaries: Mapping[str, Summary], out_dir: str | Path) -> list[Path]:
    return FIGURES[name].make(summaries, out_dir)


def render(name: str, summaries: Mapping[str, Summary]) -> Figure | None:
    """The finished figure ``name`` (laid out, not saved); None when its stage is missing."""
    module = FIGURES[name]
    return style.render(summaries, module.STAGE, module.NAME, module.draw)
