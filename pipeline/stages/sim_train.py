"""Section III / Fig. 4: MADQN and single-agent DQN trained on the CC simulator."""

from madqn.robot.cc import CCPlant
from madqn.run import train
from pipeline.engine.context import StageContext
from pipeline.stages.common import make_controller, termination

CONFIG = ("seeds", "seed", "agent", "baseline_dqn", "task", "sim_train")


def upstream(cfg) -> list[str]:
    return []


def compute(ctx: StageContext) -> dict:
    opts = ctx.cfg.sim_train
    ctx.meta["target_mm"] = list(opts.target_mm)
    for agent in (ctx.cfg.agent, ctx.cfg.baseline_dqn):
        label = agent.kind
        ctrl = make_controller(agent, len(ctx.seeds), ctx.seeds)
        if not ctrl.discrete:
            raise ValueError("sim_train trains learning agents; agent=kmoc does not learn")
        plants = [CCPlant() for _ in ctx.seeds]
        tags = dict(condition=label, controller=label, shield=False)
        res = train(ctrl, plants, list(opts.target_mm), int(opts.episodes), seeds=ctx.seeds,
                    termination=termination(ctx.cfg),
                    recorder=ctx.recorder(source="cc", **tags,
                                          total_episodes=int(opts.episodes) * len(plants)))
        ctx.add(res, **tags)
        ctrl.save(ctx.workdir / f"{label}.pt")
    return {}
