"""Section IV-C / Fig. 7: circle, square and infinity in free space, shield on and off.

Each condition starts from the hardware-trained weights and keeps learning online.
"""

from madqn.run import run_trajectory
from madqn.shield import OFF
from pipeline.engine.context import StageContext
from pipeline.stages.common import after_hw_train, path_of, shield_on, trained_policy

CONFIG = ("seeds", "seed", "robot", "plant", "effects", "scene.gravity", "agent", "shield",
          "trajectory")

upstream = after_hw_train


def compute(ctx: StageContext) -> dict:
    opts = ctx.cfg.trajectory
    label = ctx.cfg.agent.kind
    conditions = [
        ctx.condition(dict(condition=f"{shape}/{'shield' if on else 'no_shield'}",
                           controller=label, shield=on, trajectory=shape),
                      trained_policy(ctx), path_of(opts.paths[shape]),
                      shield=shield_on(ctx.cfg) if on else OFF)
        for shape in opts.shapes for on in (True, False)]
    ctx.run(run_trajectory, conditions, lead_in_steps=int(opts.lead_in_steps))
    return {}
