"""Section IV-C / Fig. 7: circle, square and infinity in free space, shield on and off.

Each condition starts from the hardware-trained weights and keeps learning online.
"""

from madqn.run import run_trajectory
from madqn.shield import OFF
from pipeline.stages.common import StageContext, load_checkpoint, path_of, shield_on

CONFIG = ("seeds", "seed", "robot", "plant", "effects", "scene.gravity", "agent", "shield",
          "trajectory")


def upstream(cfg) -> list[str]:
    return ["hw_train"]


def compute(ctx: StageContext) -> dict:
    c = ctx.cfg.trajectory
    label = ctx.cfg.agent.kind
    for shape in c.shapes:
        path = path_of(c.paths[shape])
        for on in (True, False):
            ctrl = load_checkpoint(ctx.upstream["hw_train"], label)
            tags = dict(condition=f"{shape}/{'shield' if on else 'no_shield'}",
                        controller=label, shield=on, trajectory=shape)
            res = run_trajectory(ctx.plants(), ctrl, path,
                                 shield=shield_on(ctx.cfg) if on else OFF,
                                 lead_in_steps=int(c.lead_in_steps), seeds=ctx.seeds,
                                 recorder=ctx.recorder(**tags))
            ctx.add(res, **tags)
    return {}
