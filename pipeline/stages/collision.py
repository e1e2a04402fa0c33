"""Section IV-F / Fig. 11: the circle under two 2 N rod contacts at mid length."""

from madqn.run import run_trajectory
from pipeline.engine.context import StageContext
from pipeline.engine.plants import scene_description
from pipeline.stages.common import after_hw_train, path_of, shield_on, trained_policy

CONFIG = ("seeds", "seed", "robot", "plant", "effects", "scene.gravity", "scene.rod", "agent",
          "shield", "collision", "trajectory.lead_in_steps")

upstream = after_hw_train


def compute(ctx: StageContext) -> dict:
    opts, cfg = ctx.cfg.collision, ctx.cfg
    label = cfg.agent.kind
    contacts = [[float(a), float(b)] for a, b in opts.contacts_s]
    ctx.meta.update(rod_contacts_s=contacts, rod_force_N=float(opts.force_N))
    period = float(opts.path.period_s)
    path = path_of(opts.path, loops=float(opts.duration_s) / period)
    rod = dict(rod_force_N=float(opts.force_N), rod_contacts_s=tuple(tuple(w) for w in contacts))
    circle = ctx.condition(dict(condition="circle/rod", controller=label, shield=True,
                                trajectory="circle"),
                           trained_policy(ctx), path, shield=shield_on(cfg),
                           log_scene=scene_description(cfg, "rod", **rod), scene="rod", **rod)
    ctx.run(run_trajectory, [circle], lead_in_steps=int(cfg.trajectory.lead_in_steps))
    return {}
