"""Section IV-D / Figs. 8 and 9: point (10, 8) under 0/10/30 g; circle and square at 30 g
against KMOC. The robot was trained without payload; MADQN keeps learning online."""

from madqn.run import run_episodes, run_trajectory
from pipeline.engine.context import StageContext
from pipeline.stages.common import (
    after_hw_train,
    kmoc_baselines,
    path_of,
    shield_on,
    termination,
    trained_policy,
)

CONFIG = ("seeds", "seed", "robot", "plant", "effects", "scene.gravity", "agent", "baseline_kmoc",
          "task", "shield", "payload", "trajectory.paths", "trajectory.lead_in_steps")

upstream = after_hw_train


def compute(ctx: StageContext) -> dict:
    opts, cfg = ctx.cfg.payload, ctx.cfg
    label, n = cfg.agent.kind, len(ctx.seeds)
    ctx.meta["point_target_mm"] = list(opts.point_target_mm)
    points = [ctx.condition(dict(condition=f"point/{grams:g}g", controller=label, shield=True,
                                 payload_g=float(grams)),
                            trained_policy(ctx), opts.point_target_mm, shield=shield_on(cfg),
                            payload_g=grams)
              for grams in opts.payloads_g]
    ctx.run(run_episodes, points, n_episodes=int(opts.episodes), termination=termination(cfg))
    grams = float(opts.trajectory_payload_g)
    paths = [
        ctx.condition(dict(condition=f"{shape}/{who}", controller=who, shield=ctrl.discrete,
                           trajectory=shape, payload_g=grams),
                      ctrl, path_of(cfg.trajectory.paths[shape]), shield=shield_on(cfg),
                      payload_g=grams)
        for shape in opts.shapes
        for who, ctrl in [(label, trained_policy(ctx)), *kmoc_baselines(cfg, n, ctx.seeds)]]
    ctx.run(run_trajectory, paths, lead_in_steps=int(cfg.trajectory.lead_in_steps))
    return {}
