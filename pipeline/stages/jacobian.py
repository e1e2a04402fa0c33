"""The mechanism the paper names for KMOC's errors: the twin's measured tip Jacobian
against the CC model's, over the workspace, at each payload of the payload stage.

"This is due to the inaccuracy of the analytical Jacobian model developed under the
constant curvature assumption in capturing the robot motion under a large external
payload" (Section IV-D). Probed by finite differences on the noiseless twin
(:mod:`madqn.robot.probe`); one row per payload and cable pull. ``surface_error_mm``: the
twin's tip height above the CC surface at its own (x, y), what the 3-D KMOC step meets.
"""

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from madqn.plant import make_plant
from madqn.robot.probe import (
    jacobian_error,
    ramped_tip_mm,
    surface_error_mm,
    tip_jacobian,
    workspace_pulls,
)
from madqn.run import EPISODE_COLUMNS, RunResult
from pipeline.engine.context import StageContext

CONFIG = ("robot.params", "payload.payloads_g")


def upstream(cfg) -> list[str]:
    return []


def compute(ctx: StageContext) -> dict:
    params = OmegaConf.to_container(ctx.cfg.robot.params)
    pulls = workspace_pulls()
    rows = []
    for grams in ctx.cfg.payload.payloads_g:
        def make(grams=float(grams)):
            return make_plant("twin", effects=False, payload_g=grams, **params)

        plant = make()
        jac = tip_jacobian(make, pulls)
        err = jacobian_error(jac, pulls, plant.params.length_mm, plant.r_mm)
        tips = np.stack([ramped_tip_mm(make, q) for q in pulls])
        height = surface_error_mm(tips, plant.params.length_mm, plant.r_mm)
        bend_deg = np.rad2deg(np.hypot(pulls[:, 0], pulls[:, 1]) / plant.r_mm)
        for k, q in enumerate(pulls):
            rows.append({"seed": 0, "payload_g": float(grams), "q_pitch_mm": q[0],
                         "q_yaw_mm": q[1], "bend_deg": bend_deg[k],
                         "jacobian_error": err[k], "surface_error_mm": height[k],
                         "j_xp": jac[k, 0, 0], "j_xq": jac[k, 0, 1],
                         "j_yp": jac[k, 1, 0], "j_yq": jac[k, 1, 1]})
    ctx.add(RunResult(pd.DataFrame(rows), pd.DataFrame(columns=EPISODE_COLUMNS)),
            condition="jacobian")
    return {}
