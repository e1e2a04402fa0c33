"""Extra figure: the tip's response to a cable step under the hung 30 g, on both engines.

(a) The tip's displacement along the step against time: MuJoCo with the payload hung on its
string and rigidly fixed, and the quasi-static twin (at its new equilibrium one control
period after the step). (b) The tip across the step (the swing's sideways part) in the
same time. The legend gives each MuJoCo response's overshoot, settling time and measured
swing frequency beside the hand estimate (string and segment in series).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from pipeline.figures import style
from pipeline.results.stage_frames import Summary

NAME = "fig_step_response"
STAGE = "dynamics"
ENGINES = {"mujoco_hung": ("MuJoCo, payload hung", 0), "mujoco_rigid": ("MuJoCo, payload rigid", 1),
           "twin": ("quasi-static twin", 2)}


def _label(name: str, ep) -> str:
    label = ENGINES[name][0]
    if ep is None:
        return label
    settle = "not settled" if not np.isfinite(ep.settling_s) else f"settles {ep.settling_s:.2f} s"
    return (f"{label}: overshoot {100 * ep.overshoot:.0f} %, {settle}, "
            f"swing {ep.swing_hz:.2f} Hz (estimate {ep.swing_hz_estimate:.2f} Hz)")


def draw(summary: Summary) -> Figure:
    """Both panels from the ``dynamics`` summary."""
    steps, episodes = summary.steps, summary.episodes
    fig, axes = style.figure(style.DOUBLE_IN, 2.6, ncols=2)
    for name, (_, i) in ENGINES.items():
        rows = steps[steps["engine"] == name].sort_values("t_s")
        if rows.empty:
            continue
        tip = rows[["x_mm", "y_mm", "z_mm"]].to_numpy()
        final = tip[-1] if name == "twin" else episodes.loc[
            episodes["engine"] == name, ["final_x_mm", "final_y_mm", "final_z_mm"]].to_numpy()[0]
        step = final - tip[0]
        along = (tip - tip[0]) @ step / np.linalg.norm(step)
        across_dir = np.cross(step, [0.0, 0.0, 1.0])
        across = (tip - tip[0]) @ across_dir / max(np.linalg.norm(across_dir), 1e-12)
        look = style.ramp(i, len(ENGINES))
        ep = episodes[episodes["engine"] == name]
        kw = dict(color=look.color, linestyle=look.linestyle, linewidth=1.0,
                  drawstyle="steps-post" if name == "twin" else "default")
        axes[0, 0].plot(rows["t_s"], along, label=_label(name, None if ep.empty else
                                                         ep.iloc[0]), **kw)
        axes[0, 1].plot(rows["t_s"], across, **kw)
    axes[0, 0].set(xlabel="time after the step (s)", ylabel="tip along the step (mm)",
                   title="(a) along the step")
    axes[0, 1].set(xlabel="time after the step (s)", ylabel="tip across the step (mm)",
                   title="(b) across the step")
    style.legend_below(axes[0, 0], ncol=1)
    return fig


make = style.maker(NAME, STAGE, draw)
