"""Section IV-B / Fig. 6: off-policy training on the robot (the twin, or a remote robot).

Algorithm 1, the paper's training loop, shields the chosen actions; only the simulation
training is said to run without the shield. ``hw_train.shield=false`` trains unshielded.
Training shields with the paper's K and beta (:func:`training_shield`), so the test-time
``shield.K_mm`` and ``shield.beta`` that experiments and sweeps vary do not retrain it.
"""

import shutil
from pathlib import Path

from madqn.record import FileCheckpoints
from madqn.run import train
from madqn.shield import OFF, ShieldConfig
from pipeline.engine.config import HW_TRAIN_INITS
from pipeline.engine.context import StageContext
from pipeline.stages.common import load_checkpoint, make_controller, termination

CONFIG = ("seeds", "seed", "robot", "plant", "effects", "scene.gravity", "agent", "baseline_dqn",
          "task", "shield.distance", "shield.safe_set", "shield.min_boundary_mm", "hw_train")


def upstream(cfg) -> list[str]:
    if cfg.hw_train.init not in HW_TRAIN_INITS:
        raise ValueError(f"hw_train.init must be one of {HW_TRAIN_INITS}, "
                         f"got {cfg.hw_train.init!r}")
    return ["sim_train"] if cfg.hw_train.init == "sim" else []


def compute(ctx: StageContext) -> dict:
    opts = ctx.cfg.hw_train
    ctx.meta.update(target_mm=list(opts.target_mm), init=opts.init)
    # on a robot, every finished episode is kept: a rerun after a lost link goes on from it
    resume = Path(ctx.cfg.cache.dir) / ctx.name / f"{ctx.key}.resume"
    on_robot = ctx.cfg.plant.kind == "remote"
    for agent in (ctx.cfg.agent, ctx.cfg.baseline_dqn):
        label = agent.kind
        if opts.init == "sim":
            ctrl = load_checkpoint(ctx.upstream["sim_train"], label)
        else:
            ctrl = make_controller(agent, len(ctx.seeds), ctx.seeds)
        tags = dict(condition=label, controller=label, shield=bool(opts.shield))
        res = train(ctrl, ctx.plants(), list(opts.target_mm), int(opts.episodes),
                    shield=training_shield(ctx.cfg) if opts.shield else OFF, seeds=ctx.seeds,
                    termination=termination(ctx.cfg),
                    recorder=ctx.recorder(total_episodes=int(opts.episodes) * len(ctx.seeds),
                                          **tags),
                    checkpoints=FileCheckpoints(resume / f"{label}.pt") if on_robot else None)
        ctx.add(res, **tags)
        ctrl.save(ctx.workdir / f"{label}.pt")
    shutil.rmtree(resume, ignore_errors=True)  # the stage's entry holds it all now
    return {}


def training_shield(cfg) -> ShieldConfig:
    """Algorithm 1's shield: the paper's K and beta (the ShieldConfig defaults), with the
    configured reading of Algorithm 2 (distance, safe set, floor): the keys in CONFIG."""
    s = cfg.shield
    return ShieldConfig(distance=s.distance, safe_set=s.safe_set,
                        min_boundary_mm=float(s.min_boundary_mm))
