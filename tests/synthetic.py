"""Synthetic stage summaries for the figure and table tests: every stage's steps and
episodes with seed means exactly at given levels (the paper's reported values unless
overridden), so a figure or a table row can be checked against a known number."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from pipeline.results.paper import load_reported
from pipeline.results.stage_frames import Summary

SEED_FACTOR = {0: 0.95, 1: 1.0, 2: 1.05}  # mean exactly 1: seed means equal the levels
PATTERN = np.sqrt([0.5, 1.5])  # RMS exactly 1 over any even number of samples


def point_pattern(n: int) -> np.ndarray:
    """``n >= 10`` episode errors of RMS exactly 1, falling: two at 2, then the rest level
    (a success rate under a band between the two rises with the episodes, Fig. 8(a))."""
    return np.r_[2.0, 2.0, np.full(n - 2, np.sqrt((n - 8) / (n - 2)))]
DT_S = 0.05
STEP_COLUMNS = [
    "seed", "episode", "step", "t_s", "phase", "target_x_mm", "target_y_mm", "tip_x_mm",
    "tip_y_mm", "tip_z_mm", "true_tip_x_mm", "true_tip_y_mm", "error_mm", "delta_x_mm",
    "delta_y_mm", "chosen_pitch_mm", "chosen_yaw_mm", "action_pitch_mm", "action_yaw_mm",
    "boundary_pitch_mm", "boundary_yaw_mm", "reward_pitch", "reward_yaw", "q_pitch_mm",
    "q_yaw_mm", "contact_N", "payload_g", "epsilon"]
Levels = Mapping[tuple[str, str], float]


# KMOC's readings beside the closed loop (docs/readings.md item 16): RMS factors on it
KMOC_OTHERS = (("kmoc_2d", 1.2), ("kmoc_open", 2.0))

def _path(shape: str, n: int) -> np.ndarray:
    """A target path ``(n, 2)`` in mm."""
    u = np.linspace(0, 2 * np.pi, n, endpoint=False)
    if shape == "infinity":
        return np.c_[10 * np.sin(u), 5 * np.sin(2 * u)]
    if shape.startswith("y"):
        return np.c_[np.linspace(-15, 15, n), np.full(n, float(shape[1:]))]
    if shape == "square":
        return np.c_[10 * np.clip(2 * np.cos(u), -1, 1), 10 * np.clip(2 * np.sin(u), -1, 1)]
    return np.c_[10 * np.cos(u), 10 * np.sin(u)]


def _steps(target_mm: np.ndarray, error_mm: np.ndarray, phase: list[str], seed: int,
           **columns: object) -> pd.DataFrame:
    """Step rows whose tip sits ``error_mm`` away from the target."""
    n = len(error_mm)
    angle = np.linspace(0, 14 * np.pi, n)
    tip = target_mm + error_mm[:, None] * np.c_[np.cos(angle), np.sin(angle)]
    data: dict[str, object] = dict.fromkeys(STEP_COLUMNS, 0.0)
    data.update(seed=seed, episode=0, step=np.arange(n), t_s=np.arange(n) * DT_S,
                phase=phase, target_x_mm=target_mm[:, 0], target_y_mm=target_mm[:, 1],
                tip_x_mm=tip[:, 0], tip_y_mm=tip[:, 1], true_tip_x_mm=tip[:, 0],
                true_tip_y_mm=tip[:, 1], error_mm=error_mm, epsilon=0.01, **columns)
    return pd.DataFrame(data)


def _episodes(final_mm: np.ndarray, steps: np.ndarray, seed: int,
              **columns: object) -> pd.DataFrame:
    """Episode rows with the given final errors and step counts."""
    n = len(final_mm)
    return pd.DataFrame({
        "seed": seed, "episode": np.arange(n), "steps": steps, "final_error_mm": final_mm,
        "episode_error_mm": final_mm,
        "mean_error_mm": final_mm, "reward_pitch": -10 * final_mm, "reward_yaw": -12 * final_mm,
        "terminated": True, "wall_s": 0.01 * steps, "sim_s": DT_S * steps, **columns})


def track(stage: str, condition: str, shape: str, level: float, controller: str,
           shield: bool, n: int = 40, lead_in: int = 4, **extra: object) -> tuple[list, list]:
    """A tracked path with ``n`` track steps of RMS ``level`` after a ``lead_in``-step
    lead-in of large error (which no metric may count)."""
    steps, episodes = [], []
    for seed, factor in SEED_FACTOR.items():
        cols = dict(stage=stage, condition=condition, controller=controller, shield=shield,
                    **extra)
        error = np.r_[np.full(lead_in, 10.0), level * factor * np.resize(PATTERN, n)]
        target = np.r_[np.repeat(_path(shape, n)[:1], lead_in, axis=0), _path(shape, n)]
        # the unshielded runs reverse their cable steps each step (Section IV-C's babbling)
        sign = np.ones(n + lead_in) if shield else (-1.0) ** np.arange(n + lead_in)
        steps.append(_steps(target, error, ["lead_in"] * lead_in + ["track"] * n, seed,
                            **{"action_pitch_mm": 0.1 * sign, "action_yaw_mm": 0.1 * sign,
                               **cols}))
        episodes.append(_episodes(error[-1:], np.array([n + lead_in]), seed, **cols))
    return steps, episodes


def _points(stage: str, condition: str, level: float, controller: str, shield: bool,
            n: int = 20, steady: bool = False, **extra: object) -> tuple[list, list]:
    """Point episodes whose final errors have RMS ``level`` (one step row per episode),
    falling as the episodes repeat (Figs. 8 and 10: online learning)."""
    steps, episodes = [], []
    for seed, factor in SEED_FACTOR.items():
        cols = dict(stage=stage, condition=condition, controller=controller, shield=shield,
                    **extra)
        # the foam's 2-D targets are "steady throughout the 20 steps" (Section IV-E): level
        final = level * factor * (np.ones(n) if steady else point_pattern(n))
        ep = _episodes(final, np.full(n, 50), seed, **cols)
        st = _steps(np.tile([10.0, 8.0], (n, 1)), final, ["point"] * n, seed, **cols)
        steps.append(st.assign(episode=np.arange(n)))
        episodes.append(ep)
    return steps, episodes


def _training(stage: str, levels: Levels, hw: Mapping) -> Summary:
    """MADQN falls through the reported windowed RMS values; DQN stays high."""
    windows = hw["madqn_rms_after_episodes"]
    madqn = np.repeat([float(v) for v in windows.values()], 25)
    madqn = np.r_[madqn, np.full(100 - len(madqn), float(hw["madqn_rolling_error_after_100"]))]
    if stage == "sim_train":  # Fig. 4: the return levels off at episode 65 (55 + the window)
        madqn = np.r_[np.full(55, madqn[0]), np.full(45, madqn[-1])]
    steps, episodes = [], []
    for controller, curve, length in (("madqn", madqn, 60), ("dqn", None, 200)):
        if curve is None:  # the single agent oscillates (Fig. 4): +-40 % episode to episode
            curve = levels.get((stage, controller), 1.5) * (
                1 + 0.4 * np.resize([1.0, -1.0, 0.5, -0.5], 100))
        for seed, factor in SEED_FACTOR.items():
            cols = dict(stage=stage, condition=controller, controller=controller, shield=False)
            episodes.append(_episodes(curve * factor, np.full(100, length), seed, **cols,
                                      terminated=controller == "madqn"))
            steps.append(_steps(np.tile([10.0, -10.0], (100, 1)), curve * factor,
                                ["train"] * 100, seed, **cols).assign(episode=np.arange(100)))
    return Summary(pd.concat(steps, ignore_index=True), pd.concat(episodes, ignore_index=True))


def _summary(parts: list[tuple[list, list]], meta: dict | None = None) -> Summary:
    steps = [s for p in parts for s in p[0]]
    episodes = [e for p in parts for e in p[1]]
    return Summary(pd.concat(steps, ignore_index=True), pd.concat(episodes, ignore_index=True),
                   meta or {})


def _collision(rep: Mapping, level: float) -> Summary:
    """A 500 s circle at 1 Hz; one peak of the reported size inside each contact window."""
    starts, duration = rep["contact_start_s"], rep["contact_duration_s"]
    steps, episodes = [], []
    for seed, factor in SEED_FACTOR.items():
        t_s = np.arange(500.0)
        error = np.full(t_s.size, level)
        force = np.zeros(t_s.size)
        for start, peak in zip(starts, rep["max_error_during_contact"], strict=True):
            inside = (t_s >= start) & (t_s <= start + duration)
            force[inside] = rep["force_N"]
            error[int(start) + 10] = peak * factor
        cols = dict(stage="collision", condition="circle/rod", controller="madqn", shield=True,
                    trajectory="circle")
        steps.append(_steps(_path("circle", t_s.size), error, ["track"] * t_s.size, seed,
                            **cols).assign(t_s=t_s, contact_N=force))
        episodes.append(_episodes(error[-1:], np.array([t_s.size]), seed, **cols))
    return Summary(pd.concat(steps, ignore_index=True), pd.concat(episodes, ignore_index=True),
                   {"rod_contacts_s": [[s, duration] for s in starts],
                    "rod_force_N": rep["force_N"]})


def synthetic_summaries(levels: Levels | None = None) -> dict[str, Summary]:
    """Every stage, three seeds, short runs; seed-mean RMS equals the reported value
    unless ``levels[(stage, condition)]`` overrides it (then that level in mm)."""
    rep, lv = load_reported(), dict(levels or {})

    def at(stage: str, condition: str, default: float) -> float:
        return lv.get((stage, condition), default)

    traj = [track("trajectory", f"{shape}/{sh}", shape, at("trajectory", f"{shape}/{sh}",
                                                              rep["trajectory"][sh][shape]["rms"]),
                   "madqn", sh == "shield", trajectory=shape)
            for sh in ("shield", "no_shield") for shape in ("circle", "square", "infinity")]
    pay = [_points("payload", f"point/{g}g", at("payload", f"point/{g}g", v), "madqn", True,
                   payload_g=float(g)) for g, v in rep["payload"]["point_rms"].items()]
    pay += [track("payload", f"{shape}/{c}", shape, at("payload", f"{shape}/{c}", v), c,
                   c == "madqn", trajectory=shape, payload_g=30.0)
            for c, shapes in rep["payload"]["trajectory_30g"].items()
            for shape, v in shapes.items()]
    # KMOC's other readings, no report of their own: above the closed loop's
    pay += [track("payload", f"{shape}/{c}", shape, at("payload", f"{shape}/{c}", k * v), c,
                  False, trajectory=shape, payload_g=30.0)
            for shape, v in rep["payload"]["trajectory_30g"]["kmoc"].items()
            for c, k in KMOC_OTHERS]
    foam_rms = {**rep["foam"]["shield_point_rms"],
                "10,16": rep["foam"]["shield_point_max_10_16"] / point_pattern(20).max()}
    foam = [_points("foam", f"point/{t}/{sh}", at("foam", f"point/{t}/{sh}", v * scale),
                    "madqn", sh == "shield", steady=t != "10,16", target=t)
            for t, v in foam_rms.items() for sh, scale in (("shield", 1.0), ("no_shield", 2.0))]
    for line, v in rep["foam"]["shield_line_rms"].items():
        foam += [track("foam", f"line/{line}/{c}", line, at("foam", f"line/{line}/{c}", v * k),
                        c.split("_")[0], c == "madqn_shield", line=line)
                 for c, k in (("madqn_shield", 1.0), ("madqn_no_shield", 1.6), ("kmoc", 2.0))]
        foam += [track("foam", f"line/{line}/{c}", line,
                       at("foam", f"line/{line}/{c}", v * 1.5 * k), c, False, line=line)
                 for c, k in KMOC_OTHERS]
    nit = [track("nitinol", f"{shape}/{c}", shape, at("nitinol", f"{shape}/{c}",
                                                       rep["nitinol"][c][shape]), c, c == "madqn",
                  trajectory=shape, payload_g=10.0)
           for c in ("madqn", "kmoc") for shape in ("circle", "square")]
    nit += [track("nitinol", f"{shape}/{c}", shape,
                  at("nitinol", f"{shape}/{c}", k * rep["nitinol"]["kmoc"][shape]),
                  c, False, trajectory=shape, payload_g=10.0)
            for shape in ("circle", "square") for c, k in KMOC_OTHERS]
    # Section II-C: a larger K arrives later, a smaller one oscillates more
    sweep = [track("shield_sweep", f"K={k:g}/beta={b:g}", "circle", 0.45 - 0.05 * k + b,
                    "madqn", True, lead_in=3 + k, K_mm=float(k), beta=b)
             for k in (1, 2, 4) for b in (0.05, 0.1)]
    return {"sim_train": _training("sim_train", lv, rep["hw_train"]),
            "hw_train": _training("hw_train", lv, rep["hw_train"]),
            "trajectory": _summary(traj), "payload": _summary(pay), "foam": _summary(foam),
            "collision": _collision(rep["collision"], at("collision", "circle/rod", 0.2)),
            "nitinol": _summary(nit), "shield_sweep": _summary(sweep),
            "jacobian": _jacobian(), "dynamics": _dynamics()}


def _dynamics() -> Summary:
    """Step responses: a damped swing on each MuJoCo engine, the twin's step one period on."""
    t = np.linspace(0.0, 2.0, 401)
    rows, episodes = [], []
    for engine, hz, over in (("mujoco_hung", 3.0, 0.2), ("mujoco_rigid", 9.0, 0.6)):
        along = 5.0 * (1 - (1 + over) * np.exp(-3 * t) * np.cos(2 * np.pi * hz * t))
        rows.append(pd.DataFrame({"engine": engine, "t_s": t, "x_mm": along,
                                  "y_mm": 0.1 * np.sin(2 * np.pi * hz * t), "z_mm": 0.0}))
        episodes.append({"engine": engine, "overshoot": over, "settling_s": 1.0,
                         "swing_hz": hz, "swing_hz_estimate": 0.9 * hz, "final_x_mm": 5.0,
                         "final_y_mm": 0.0, "final_z_mm": 0.0})
    tt = np.arange(41) * 0.05
    rows.append(pd.DataFrame({"engine": "twin", "t_s": tt, "x_mm": np.where(tt > 0, 5.0, 0.0),
                              "y_mm": 0.0, "z_mm": 0.0}))
    return Summary(pd.concat(rows, ignore_index=True), pd.DataFrame(episodes), {})


def _jacobian() -> Summary:
    """Jacobian-probe rows: the CC model's error grows with bend and payload; the
    cross terms stay small (Section II-C)."""
    bend = np.repeat(np.linspace(0.0, 80.0, 5), 4)
    rows = [pd.DataFrame({"seed": 0, "payload_g": g, "bend_deg": bend,
                          "jacobian_error": 0.05 + 0.001 * g + 0.0005 * bend,
                          "surface_error_mm": -0.01 * g * bend / 80.0,
                          "j_xp": 4.6, "j_xq": 0.002 * bend, "j_yp": -0.002 * bend, "j_yq": 4.6})
            for g in (0.0, 10.0, 30.0)]
    return Summary(pd.concat(rows, ignore_index=True), pd.DataFrame(), {})
