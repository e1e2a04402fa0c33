"""Beyond the paper: the robustness map, which claims hold under which assumptions.

``robustness.point=<assumption>@<level>`` computes one point (its data stages, each an
ordinary cached stage keyed by the point's configuration): `make robustness` runs the
points as a Hydra multirun. Without a point the stage collects: it computes the default
point's stages and any missing point, evaluates the claims on every point and writes
``robustness.csv``, ``fig_robustness.{png,pdf}`` and ``robustness.md`` (the map read in
words), copied to ``figures.out_dir``. See pipeline/results/robustness_map.py.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from pipeline.engine.context import StageContext
from pipeline.results import robustness_map as rm

CONFIG = ("seeds", "seed", "robustness")
# compute resolves each point's stages from the whole config: not strict, since the keys
# of those stages (key_extra) already key every value they read
STRICT = False
OUTPUTS = ("robustness.csv", "robustness.md")


def upstream(cfg) -> list[str]:
    # collecting: the default point's stages, which the runner prefetches side by side
    return [] if cfg.robustness.point else list(rm.CLAIM_STAGES)


def _point_keys(cfg, point: rm.Point) -> dict[str, str]:
    from pipeline.engine.runner import Resolver

    resolver = Resolver(rm.apply(cfg, point))
    return {s: resolver.key(s) for s in point.stages}


def key_extra(cfg) -> dict:
    """Every point's stage keys (and the claim and figure code) key the map."""
    from pipeline.engine.cache import source_fingerprint

    if cfg.robustness.point:
        point = rm.point_by_id(cfg, cfg.robustness.point)
        return {"points": {point.id: _point_keys(cfg, point)}}
    run, skipped = rm.plan(cfg)
    code = source_fingerprint((*(f"pipeline/results/{m}.py" for m in (
        "paper", "claims", "verdict", "seed_metrics", "margins", "robustness_map",
        "robustness_text")),
        "pipeline/figures/fig_robustness.py"))
    return {"points": {p.id: _point_keys(cfg, p) for p in run}, "skipped": skipped,
            "code": code}


def _ensure(cfg, point: rm.Point) -> dict:
    """The point's stage entries, computing the missing ones (upstream side by side)."""
    from pipeline.engine.runner import Resolver

    resolver = Resolver(rm.apply(cfg, point))
    out = {}
    for stage in point.stages:
        resolver.prefetch(stage, int(cfg.jobs))
        out[stage] = resolver.ensure(stage)
    return out


def compute(ctx: StageContext) -> dict:
    from pipeline.figures import fig_robustness
    from pipeline.results import robustness_text as robustness_reading
    from pipeline.results.stage_frames import from_entry

    cfg = ctx.cfg
    if cfg.robustness.point:
        point = rm.point_by_id(cfg, cfg.robustness.point)
        reason = rm.skip_reason(cfg, point)
        if reason:
            return {"point": point.id, "skipped": reason, "files": []}
        rm.check_stages(cfg, point)
        return {"point": point.id, "entries": {s: e.key for s, e in _ensure(cfg, point).items()},
                "files": []}
    run, skipped = rm.plan(cfg)
    default = {s: from_entry(e) for s, e in ctx.upstream.items()}
    evaluated = {rm.DEFAULT: rm.evaluate_claims(default)}
    for point in run:
        moved = {s: from_entry(e) for s, e in _ensure(cfg, point).items()}
        evaluated[point.id] = rm.evaluate_claims({**default, **moved})
    table = rm.table(evaluated, cfg, run)
    table.to_csv(ctx.workdir / OUTPUTS[0], index=False)
    (ctx.workdir / OUTPUTS[1]).write_text(robustness_reading.reading(table, skipped))
    figures = fig_robustness.make(table, ctx.workdir)
    return {"files": [*OUTPUTS, *(Path(p).name for p in figures)], "skipped": skipped}


def sizes(cfg) -> str:
    """The sizes the map's points ran at, in words."""
    return (f"{cfg.seeds} seeds, {cfg.sim_train.episodes} and {cfg.hw_train.episodes} "
            f"training episodes, {cfg.payload.episodes} point episodes per payload, "
            f"{cfg.foam.repeats} per foam target, a {cfg.collision.duration_s:g} s collision run")


def publish(entry, cfg) -> list[Path]:
    """Copy the map's files to ``figures.out_dir`` (a point publishes nothing); the
    reading gains how its default column compares with the headline claims published
    there (``claims.csv``), read at publish time so it is never stale."""
    import pandas as pd

    from pipeline.results.robustness_text import against_headline

    out = Path(cfg.figures.out_dir)
    files = entry.manifest["meta"].get("files", [])
    if files:
        out.mkdir(parents=True, exist_ok=True)
    for name in files:
        shutil.copy2(entry.path / name, out / name)
    headline = out / "claims.csv"
    if OUTPUTS[1] in files and headline.exists():
        table = pd.read_csv(entry.path / OUTPUTS[0])
        with open(out / OUTPUTS[1], "a") as md:
            md.write("\n" + against_headline(table, pd.read_csv(headline), sizes(cfg)))
    return [out / name for name in files]
