"""Section IV-D / Figs. 8 and 9: point (10, 8) under 0/10/30 g; circle and square at 30 g
against KMOC. The robot was trained without payload; MADQN keeps learning online."""

from madqn.run import run_episodes, run_trajectory
from pipeline.stages.common import (
    StageContext,
    load_checkpoint,
    make_controller,
    path_of,
    shield_on,
)

CONFIG = ("seeds", "seed", "robot", "plant", "effects", "scene.gravity", "agent", "baseline_kmoc",
          "shield", "payload", "trajectory.paths", "trajectory.lead_in_steps")


def upstream(cfg) -> list[str]:
    return ["hw_train"]


def compute(ctx: StageContext) -> dict:
    c, cfg = ctx.cfg.payload, ctx.cfg
    label, n = cfg.agent.kind, len(ctx.seeds)
    ctx.meta["point_target_mm"] = list(c.point_target_mm)
    for grams in c.payloads_g:
        ctrl = load_checkpoint(ctx.upstream["hw_train"], label)
        tags = dict(condition=f"point/{grams:g}g", controller=label, shield=True,
                    payload_g=float(grams))
        res = run_episodes(ctx.plants(payload_g=grams), ctrl, list(c.point_target_mm),
                           int(c.episodes), shield=shield_on(cfg), seeds=ctx.seeds,
                           recorder=ctx.recorder(**tags))
        ctx.add(res, **tags)
    grams = float(c.trajectory_payload_g)
    for shape in c.shapes:
        path = path_of(cfg.trajectory.paths[shape])
        for who in (label, "kmoc"):
            ctrl = (load_checkpoint(ctx.upstream["hw_train"], label) if who == label
                    else make_controller(cfg.baseline_kmoc, n, ctx.seeds))
            tags = dict(condition=f"{shape}/{who}", controller=who, shield=ctrl.discrete,
                        trajectory=shape, payload_g=grams)
            res = run_trajectory(ctx.plants(payload_g=grams), ctrl, path,
                                 shield=shield_on(cfg), seeds=ctx.seeds,
                                 lead_in_steps=int(cfg.trajectory.lead_in_steps),
                                 recorder=ctx.recorder(**tags))
            ctx.add(res, **tags)
    return {}
