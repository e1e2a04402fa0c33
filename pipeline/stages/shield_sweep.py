"""Beyond the paper: shield sensitivity, the circle tracked for a grid of K and beta.

The same grid runs as a Hydra multirun (`make sweep`, one cached trajectory stage per
job); this stage runs it in one process so that `make figures` can draw it.
"""

from madqn.run import run_trajectory
from madqn.shield import ShieldConfig
from pipeline.engine.context import StageContext
from pipeline.stages.common import after_hw_train, path_of, shield_on, trained_policy

CONFIG = ("seeds", "seed", "robot", "plant", "effects", "scene.gravity", "agent", "shield",
          "shield_sweep", "trajectory")

upstream = after_hw_train


def compute(ctx: StageContext) -> dict:
    opts, cfg = ctx.cfg.shield_sweep, ctx.cfg
    label = cfg.agent.kind
    path = path_of(cfg.trajectory.paths[opts.shape], loops=1)  # one loop per grid point
    base = shield_on(cfg)
    conditions = [
        ctx.condition(dict(condition=f"K={K:g}/beta={beta:g}", controller=label, shield=True,
                           trajectory=opts.shape, K_mm=float(K), beta=float(beta)),
                      trained_policy(ctx), path,
                      shield=ShieldConfig(**{**base.__dict__, "K_mm": float(K),
                                             "beta": float(beta)}))
        for K in opts.K_mm for beta in opts.beta]
    ctx.run(run_trajectory, conditions, lead_in_steps=int(cfg.trajectory.lead_in_steps))
    return {}
