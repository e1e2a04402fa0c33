"""Section IV-G / Fig. 12: the miniature nitinol notched tube under a 10 g payload,
circle and square, shielded MADQN against KMOC."""

from omegaconf import OmegaConf

from madqn.plant import make_plant
from madqn.run import run_trajectory, train
from pipeline.engine.config import NITINOL_INITS
from pipeline.engine.context import StageContext
from pipeline.stages.common import (
    kmoc_baselines,
    load_checkpoint,
    make_controller,
    path_of,
    shield_on,
    termination,
)

CONFIG = ("seeds", "seed", "plant", "agent", "baseline_kmoc", "task", "shield", "nitinol")


def upstream(cfg) -> list[str]:
    if cfg.nitinol.init not in NITINOL_INITS:
        raise ValueError(f"nitinol.init must be one of {NITINOL_INITS}, "
                         f"got {cfg.nitinol.init!r}")
    return ["hw_train"] if cfg.nitinol.init == "nylon" else []


def _tube(ctx: StageContext, payload_g: float) -> dict:
    """``make_plants`` keywords of the tube under ``payload_g`` grams."""
    return dict(model="nitinol", params=OmegaConf.to_container(ctx.cfg.nitinol.robot),
                payload_g=payload_g)


def compute(ctx: StageContext) -> dict:
    opts, cfg = ctx.cfg.nitinol, ctx.cfg
    label, n = cfg.agent.kind, len(ctx.seeds)
    if opts.init == "nylon":
        ctrl = load_checkpoint(ctx.upstream["hw_train"], label)
    else:
        ctrl = make_controller(cfg.agent, n, ctx.seeds)
    plants = ctx.plants(**_tube(ctx, 0.0))
    # KMOC's CC model of this robot: the tube's own nominal length and cable offset, from
    # its model with the configured parameters (a served robot's object knows neither)
    tube = make_plant("nitinol", **OmegaConf.to_container(opts.robot))
    geometry = {"length_mm": float(tube.length_mm), "r_mm": float(tube.r_mm)}
    ctx.meta["geometry"] = geometry
    tags = dict(condition="train", controller=label, shield=False)
    ctx.add(train(ctrl, plants, list(opts.target_mm), int(opts.train_episodes), seeds=ctx.seeds,
                  termination=termination(cfg),
                  recorder=ctx.recorder(source="nitinol", **tags)), **tags)
    ctrl.save(ctx.workdir / f"{label}.pt")
    conditions = [
        ctx.condition(dict(condition=f"{shape}/{who}", controller=who, shield=agent.discrete,
                           trajectory=shape, payload_g=float(opts.payload_g)),
                      agent, path_of(opts.paths[shape]), shield=shield_on(cfg),
                      **_tube(ctx, float(opts.payload_g)))
        for shape in opts.shapes
        for who, agent in [(label, load_checkpoint(ctx.workdir, label)),
                           *kmoc_baselines(cfg, n, ctx.seeds, geometry)]]
    ctx.run(run_trajectory, conditions, lead_in_steps=int(opts.lead_in_steps))
    return {}
