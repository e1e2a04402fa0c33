"""What only the dynamic twin has: the tip's response to a cable step under a hung payload.

:func:`step_response` steps the pitch (and/or yaw) cable of the MuJoCo robot at rest under
the hung payload and records the tip at every substep; it measures the overshoot, the
settling time and the swing frequency, beside a hand estimate of the swing from the string
and the segment (docs/models.md, "The dynamic twin"):

    1 / omega^2 = l / g + m / K        [pendulum of length l in series with the segment]

``K`` the segment's lateral tip stiffness along the swing (from the chain's statics under
the same weights, a small extra tip force), ``m`` the payload, ``l`` the string (0 when
the payload is rigid: then the estimate is the loaded segment's own mode).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from madqn.plant import make_plant
from madqn.robot.chain import motor_pulls
from madqn.robot.mujoco_model import MM, cable_ctrl_m
from madqn.robot.scene import G_M_PER_S2
from madqn.robot.twin import TwinPlant

# the settling band: within this fraction of the step's tip displacement (the usual 5 %)
SETTLE_FRACTION = 0.05
# the extra tip force of the stiffness estimate, N (small against the 0.29 N of 30 g)
PROBE_FORCE_N = 1e-3


@dataclass(frozen=True)
class StepResponse:
    """The tip after a cable step: t_s (n,) s, tip_mm (n, 3) mm (every substep), the
    static tip before and after (3,) mm (the chain's), overshoot (fraction of the step
    along its direction), settling time s (nan: not within the run), the swing frequency
    measured (Hz, from the tip's zero crossings about the static tip along the step) and
    estimated (Hz, the formula above), and the segment's lateral tip stiffness N/mm."""

    t_s: np.ndarray
    tip_mm: np.ndarray
    start_mm: np.ndarray
    final_mm: np.ndarray
    overshoot: float
    settling_s: float
    swing_hz: float
    swing_hz_estimate: float
    tip_stiffness_N_per_mm: float


def tip_stiffness_N_per_mm(q_mm, direction, **params) -> float:
    """Lateral stiffness (N/mm) of the chain's tip along ``direction`` (3,) at pull q_mm."""
    twin = make_plant("twin", effects=False, **params)
    twin.reset(seed=0)
    base = twin.step(np.asarray(q_mm, dtype=float)).true_tip_mm
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    forces = twin.scene.loads(twin.t_s, twin.n_disks, twin.disk_g)[0]
    forces[-1] += PROBE_FORCE_N * d
    pts, _ = twin.chain.solve(motor_pulls(twin.q_mm), forces)
    return PROBE_FORCE_N / float(np.dot(pts[-1] - base, d))


def step_response(q_step_mm=(1.0, 0.0), payload_g: float = 30.0, duration_s: float = 4.0,
                  **params) -> StepResponse:
    """The tip's response to the cable step ``q_step_mm`` (2,) mm at t = 0 from the rest
    pose, with ``payload_g`` hung (``params``: the twin's and DynamicParams' names; the
    effects are off: no noise, no backlash)."""
    plant = make_plant("mujoco", effects=False, payload_g=payload_g, **params)
    plant.reset(seed=0)
    start = plant.tip_now_mm().copy()
    twin = make_plant("twin", effects=False, payload_g=payload_g,
                      **{k: v for k, v in params.items() if k in TwinPlant.parameter_defaults()})
    twin.reset(seed=0)
    final = twin.step(np.asarray(q_step_mm, dtype=float)).true_tip_mm
    n = int(round(duration_s / plant.dynamic.timestep_s))
    ctrl = cable_ctrl_m(plant.params, motor_pulls(np.asarray(q_step_mm, float)))
    plant.set_cables(ctrl)
    tip = np.empty((n + 1, 3))
    tip[0] = start
    for k in range(1, n + 1):
        if (k - 1) % plant.dynamic.cable_update_substeps == 0 and k > 1:
            plant.set_cables(ctrl)  # the plant's own schedule (MujocoPlant.advance)
        mujoco.mj_step(plant.model, plant.data)
        tip[k] = plant.data.site_xpos[plant._tip] / MM
    t = np.arange(n + 1) * plant.dynamic.timestep_s
    step = final - start
    size = float(np.linalg.norm(step))
    along = (tip - final) @ (step / size)  # displacement past the static tip, mm
    overshoot = float(max(along.max(), 0.0) / size)
    outside = np.flatnonzero(np.linalg.norm(tip - final, axis=1) > SETTLE_FRACTION * size)
    settling = float(t[outside[-1]]) if outside.size and outside[-1] < n else math.nan
    if not outside.size:
        settling = 0.0
    up = np.flatnonzero((along[:-1] < 0) & (along[1:] >= 0))  # upward zero crossings
    swing = (len(up) - 1) / float(t[up[-1]] - t[up[0]]) if len(up) >= 2 else math.nan
    string_m = 0.0 if plant.dynamic.payload_rigid else plant.dynamic.string_mm * MM
    k_tip = tip_stiffness_N_per_mm(q_step_mm, step, payload_g=payload_g,
                                   **{k: v for k, v in params.items()
                                      if k in TwinPlant.parameter_defaults()})
    inv_w2 = string_m / G_M_PER_S2 + (payload_g * 1e-3) / (k_tip / MM)
    estimate = 1.0 / (2 * math.pi * math.sqrt(inv_w2))
    return StepResponse(t, tip, start, final, overshoot, settling, float(swing), estimate,
                        k_tip)
