"""What only the dynamic twin has: the tip's response to a cable step under the hung 30 g,
on both engines.

"we hung different weights (0 g, 10 g, and 30 g) at the manipulator tip" (Section IV-D): a
weight on a string at the tip of an 8 g segment can swing, and the quasi-static twin
cannot. Three responses to one cable step from the rest pose: MuJoCo with the payload hung
(its string from ``plant.dynamic``), MuJoCo with it rigid, and the quasi-static twin, which
is at its new equilibrium one control period later. Effects off (no noise, no backlash);
the rows are the tip at every MuJoCo step (the twin's at every period), and the episode row
of each MuJoCo response carries its overshoot, settling time and swing frequency beside the
hand estimate (:func:`madqn.robot.mujoco_probe.step_response`).
"""

import dataclasses

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from madqn.plant import make_plant
from madqn.robot.mujoco_model import DynamicParams
from madqn.robot.mujoco_probe import step_response
from madqn.run import RunResult
from pipeline.engine.context import StageContext

CONFIG = ("robot.params", "plant", "scene.gravity", "dynamics")
LIBRARIES = ("mujoco",)  # MuJoCo's version keys this stage on every plant


def upstream(cfg) -> list[str]:
    return []


def _dynamic(cfg) -> dict:
    """plant.dynamic on plant=mujoco, the library's defaults on any other plant."""
    node = cfg.plant.get("dynamic")
    if node is None:
        return {f.name: f.default for f in dataclasses.fields(DynamicParams)}
    return OmegaConf.to_container(node)


def compute(ctx: StageContext) -> dict:
    c = ctx.cfg.dynamics
    params = OmegaConf.to_container(ctx.cfg.robot.params)
    if ctx.cfg.scene.gravity is not None:
        params["gravity"] = list(ctx.cfg.scene.gravity)
    q_step = np.array(c.q_step_mm, dtype=float)
    steps, episodes = [], []
    for engine, rigid in (("mujoco_hung", False), ("mujoco_rigid", True)):
        dyn = {**_dynamic(ctx.cfg), "payload_rigid": rigid}
        r = step_response(q_step, payload_g=float(c.payload_g), duration_s=float(c.duration_s),
                          **params, **dyn)
        steps.append(pd.DataFrame({"engine": engine, "t_s": r.t_s, "x_mm": r.tip_mm[:, 0],
                                   "y_mm": r.tip_mm[:, 1], "z_mm": r.tip_mm[:, 2]}))
        episodes.append({"engine": engine, "overshoot": r.overshoot, "settling_s": r.settling_s,
                         "swing_hz": r.swing_hz, "swing_hz_estimate": r.swing_hz_estimate,
                         "tip_stiffness_N_per_mm": r.tip_stiffness_N_per_mm,
                         "string_mm": 0.0 if rigid else float(dyn["string_mm"]),
                         "final_x_mm": r.final_mm[0], "final_y_mm": r.final_mm[1],
                         "final_z_mm": r.final_mm[2]})
    twin = make_plant("twin", effects=False, payload_g=float(c.payload_g), **params)
    obs = [twin.reset(seed=0).true_tip_mm]
    n = int(round(float(c.duration_s) / twin.dt_s))
    obs += [twin.step(q_step if k == 0 else np.zeros(2)).true_tip_mm for k in range(n)]
    tips = np.stack(obs)
    steps.append(pd.DataFrame({"engine": "twin", "t_s": np.arange(n + 1) * twin.dt_s,
                               "x_mm": tips[:, 0], "y_mm": tips[:, 1], "z_mm": tips[:, 2]}))
    frame = pd.concat(steps, ignore_index=True).assign(seed=0, payload_g=float(c.payload_g),
                                                       q_pitch_mm=q_step[0], q_yaw_mm=q_step[1])
    ctx.add(RunResult(frame, pd.DataFrame(episodes).assign(seed=0)), condition="step")
    return {}
