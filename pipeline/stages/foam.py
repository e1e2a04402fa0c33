"""Section IV-E / Fig. 10: the egg-crate foam under the robot. Points (0,8), (0,16),
(10,16) tracked 20 times each with and without the shield; lines y = 10 and y = 12 mm
with shielded MADQN, unshielded MADQN and KMOC."""

from madqn.run import run_episodes, run_trajectory
from madqn.shield import OFF
from pipeline.engine.context import StageContext
from pipeline.engine.plants import scene_description
from pipeline.stages.common import (
    after_hw_train,
    kmoc_baselines,
    path_of,
    shield_on,
    termination,
    trained_policy,
)

CONFIG = ("seeds", "seed", "robot", "plant", "effects", "scene.gravity", "scene.foam", "agent",
          "baseline_kmoc", "task", "shield", "foam", "trajectory.lead_in_steps")

upstream = after_hw_train


def compute(ctx: StageContext) -> dict:
    opts, cfg = ctx.cfg.foam, ctx.cfg
    label, n = cfg.agent.kind, len(ctx.seeds)
    scene = scene_description(cfg, "foam")
    ctx.meta["scene"] = scene
    points = [
        ctx.condition(dict(condition=f"point/{x:g},{y:g}/{'shield' if on else 'no_shield'}",
                           controller=label, shield=on, target=f"{x:g},{y:g}"),
                      trained_policy(ctx), [x, y], shield=shield_on(cfg) if on else OFF,
                      log_scene=scene, scene="foam")
        for x, y in opts.points_mm for on in (True, False)]
    ctx.run(run_episodes, points, n_episodes=int(opts.repeats), termination=termination(cfg))
    lines = []
    for name, spec in opts.lines.items():
        rivals = [(f"{label}_shield", trained_policy(ctx)),
                  (f"{label}_no_shield", trained_policy(ctx)),
                  *kmoc_baselines(cfg, n, ctx.seeds)]
        for who, ctrl in rivals:
            on = who == f"{label}_shield"
            lines.append(ctx.condition(
                dict(condition=f"line/{name}/{who}",
                     controller=label if ctrl.discrete else who, shield=on, line=name),
                ctrl, path_of(spec), shield=shield_on(cfg) if on else OFF, log_scene=scene,
                scene="foam"))
    ctx.run(run_trajectory, lines, lead_in_steps=int(cfg.trajectory.lead_in_steps))
    return {}
