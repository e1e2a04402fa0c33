"""Figures from synthetic summaries (every file is written, skipped stages are skipped,
labels come from the summaries) and from the shipped recorded set (what a machine can
check of a figure a reader reads: panel letters, legends off the data, every legend
entry drawn, one look per controller). ``synthetic_summaries`` is the shared factory of
the figure and table tests."""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from pipeline import figures
from pipeline.figures import panels as pn
from pipeline.figures import style
from pipeline.paper import load_reported
from pipeline.summaries import Summary, recorded

SEED_FACTOR = {0: 0.95, 1: 1.0, 2: 1.05}  # mean exactly 1: seed means equal the levels
PATTERN = np.sqrt([0.5, 1.5])  # RMS exactly 1 over any even number of samples
DT_S = 0.05
STEP_COLUMNS = [
    "seed", "episode", "step", "t_s", "phase", "target_x_mm", "target_y_mm", "tip_x_mm",
    "tip_y_mm", "tip_z_mm", "true_tip_x_mm", "true_tip_y_mm", "error_mm", "delta_x_mm",
    "delta_y_mm", "chosen_pitch_mm", "chosen_yaw_mm", "action_pitch_mm", "action_yaw_mm",
    "boundary_pitch_mm", "boundary_yaw_mm", "reward_pitch", "reward_yaw", "q_pitch_mm",
    "q_yaw_mm", "contact_N", "payload_g", "epsilon"]
Levels = Mapping[tuple[str, str], float]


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


def _track(stage: str, condition: str, shape: str, level: float, controller: str,
           shield: bool, n: int = 40, **extra: object) -> tuple[list, list]:
    """A tracked path with ``n`` track steps of RMS ``level`` after a 4-step lead-in of
    large error (which no metric may count)."""
    steps, episodes = [], []
    for seed, factor in SEED_FACTOR.items():
        cols = dict(stage=stage, condition=condition, controller=controller, shield=shield,
                    **extra)
        error = np.r_[np.full(4, 10.0), level * factor * np.resize(PATTERN, n)]
        target = np.r_[np.repeat(_path(shape, n)[:1], 4, axis=0), _path(shape, n)]
        steps.append(_steps(target, error, ["lead_in"] * 4 + ["track"] * n, seed, **cols))
        episodes.append(_episodes(error[-1:], np.array([n + 4]), seed, **cols))
    return steps, episodes


def _points(stage: str, condition: str, level: float, controller: str, shield: bool,
            n: int = 20, **extra: object) -> tuple[list, list]:
    """Point episodes whose final errors have RMS ``level`` (one step row per episode)."""
    steps, episodes = [], []
    for seed, factor in SEED_FACTOR.items():
        cols = dict(stage=stage, condition=condition, controller=controller, shield=shield,
                    **extra)
        final = level * factor * np.resize(PATTERN, n)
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
    steps, episodes = [], []
    for controller, curve, length in (("madqn", madqn, 60), ("dqn", None, 200)):
        if curve is None:
            curve = np.full(100, levels.get((stage, controller), 1.5))
        for seed, factor in SEED_FACTOR.items():
            cols = dict(stage=stage, condition=controller, controller=controller, shield=False)
            episodes.append(_episodes(curve * factor, np.full(100, length), seed, **cols))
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

    traj = [_track("trajectory", f"{shape}/{sh}", shape, at("trajectory", f"{shape}/{sh}",
                                                              rep["trajectory"][sh][shape]["rms"]),
                   "madqn", sh == "shield", trajectory=shape)
            for sh in ("shield", "no_shield") for shape in ("circle", "square", "infinity")]
    pay = [_points("payload", f"point/{g}g", at("payload", f"point/{g}g", v), "madqn", True,
                   payload_g=float(g)) for g, v in rep["payload"]["point_rms"].items()]
    pay += [_track("payload", f"{shape}/{c}", shape, at("payload", f"{shape}/{c}", v), c,
                   c == "madqn", trajectory=shape, payload_g=30.0)
            for c, shapes in rep["payload"]["trajectory_30g"].items()
            for shape, v in shapes.items()]
    # the open-loop KMOC reading, no report of its own: twice the closed loop's
    pay += [_track("payload", f"{shape}/kmoc_open", shape,
                   at("payload", f"{shape}/kmoc_open", 2 * v), "kmoc_open", False,
                   trajectory=shape, payload_g=30.0)
            for shape, v in rep["payload"]["trajectory_30g"]["kmoc"].items()]
    foam_rms = {**rep["foam"]["shield_point_rms"],
                "10,16": rep["foam"]["shield_point_max_10_16"] / PATTERN.max()}
    foam = [_points("foam", f"point/{t}/{sh}", at("foam", f"point/{t}/{sh}", v * scale),
                    "madqn", sh == "shield", target=t)
            for t, v in foam_rms.items() for sh, scale in (("shield", 1.0), ("no_shield", 2.0))]
    for line, v in rep["foam"]["shield_line_rms"].items():
        foam += [_track("foam", f"line/{line}/{c}", line, at("foam", f"line/{line}/{c}", v * k),
                        c.split("_")[0], c == "madqn_shield", line=line)
                 for c, k in (("madqn_shield", 1.0), ("madqn_no_shield", 1.6), ("kmoc", 2.0))]
        foam += [_track("foam", f"line/{line}/kmoc_open", line,
                        at("foam", f"line/{line}/kmoc_open", v * 3.0), "kmoc_open", False,
                        line=line)]
    nit = [_track("nitinol", f"{shape}/{c}", shape, at("nitinol", f"{shape}/{c}",
                                                       rep["nitinol"][c][shape]), c, c == "madqn",
                  trajectory=shape, payload_g=10.0)
           for c in ("madqn", "kmoc") for shape in ("circle", "square")]
    nit += [_track("nitinol", f"{shape}/kmoc_open", shape,
                   at("nitinol", f"{shape}/kmoc_open", 2 * rep["nitinol"]["kmoc"][shape]),
                   "kmoc_open", False, trajectory=shape, payload_g=10.0)
            for shape in ("circle", "square")]
    sweep = [_track("shield_sweep", f"K={k:g}/beta={b:g}", "circle", 0.2 + 0.05 * k + b,
                    "madqn", True, K_mm=float(k), beta=b) for k in (1, 2, 4) for b in (0.05, 0.1)]
    return {"sim_train": _training("sim_train", lv, rep["hw_train"]),
            "hw_train": _training("hw_train", lv, rep["hw_train"]),
            "trajectory": _summary(traj), "payload": _summary(pay), "foam": _summary(foam),
            "collision": _collision(rep["collision"], at("collision", "circle/rod", 0.2)),
            "nitinol": _summary(nit), "shield_sweep": _summary(sweep),
            "jacobian": _jacobian()}


def _jacobian() -> Summary:
    """Jacobian-probe rows: the CC model's error grows with bend and payload."""
    bend = np.repeat(np.linspace(0.0, 80.0, 5), 4)
    rows = [pd.DataFrame({"seed": 0, "payload_g": g, "bend_deg": bend,
                          "jacobian_error": 0.05 + 0.001 * g + 0.0005 * bend})
            for g in (0.0, 10.0, 30.0)]
    return Summary(pd.concat(rows, ignore_index=True), pd.DataFrame(), {})


@pytest.fixture(scope="module")
def summaries() -> dict[str, Summary]:
    return synthetic_summaries()


def test_every_figure_is_written_as_png_and_pdf(summaries, tmp_path):
    written = figures.make_all(summaries, tmp_path)
    for name in figures.FIGURES:
        for ext in ("png", "pdf"):
            path = tmp_path / f"{name}.{ext}"
            assert path in written and path.stat().st_size > 1000, path


def test_missing_stages_are_skipped(tmp_path):
    assert figures.make_all({}, tmp_path) == []
    assert not list(tmp_path.iterdir())


def test_figures_drawn_side_by_side_are_those_drawn_in_a_row(summaries, tmp_path):
    serial = figures.make_all(summaries, tmp_path / "a", meanwhile=lambda: [Path("t.md")])
    parallel = figures.make_all(summaries, tmp_path / "b", jobs=2,
                                meanwhile=lambda: [Path("t.md")])
    assert serial[-1] == parallel[-1] == Path("t.md")  # the tables' files follow
    assert sorted(p.name for p in serial) == sorted(p.name for p in parallel)
    for a in serial[:-1]:  # deterministic, and the same from another process
        assert a.read_bytes() == (tmp_path / "b" / a.name).read_bytes(), a.name


# ---------------------------------------------------------------- the figures as read
RECORDED_DIR = Path(__file__).resolve().parents[1] / "data" / "recorded"
LETTER = re.compile(r"^\(([a-z])\) \S")


@pytest.fixture(scope="module")
def recorded_figures() -> dict[str, Figure]:
    """Every figure drawn (laid out, not saved) from the shipped recorded set."""
    summaries = recorded(RECORDED_DIR)
    # the Jacobian probe runs on the model itself and is never recorded from a robot
    unrecorded = {name for name, m in figures.FIGURES.items() if m.STAGE == "jacobian"}
    drawn = {name: figures.render(name, summaries) for name in figures.FIGURES
             if name not in unrecorded}
    assert all(fig is not None for fig in drawn.values()), drawn
    return drawn


def reading_order(fig: Figure) -> list[Axes]:
    """The visible panels row by row (top first), left to right within a row."""
    axes = sorted((ax for ax in fig.axes if ax.get_visible() and ax.axison),
                  key=lambda ax: -ax.get_position().y1)
    rows: list[list[Axes]] = []
    for ax in axes:
        if rows and abs(rows[-1][0].get_position().y1 - ax.get_position().y1) < 0.05:
            rows[-1].append(ax)
        else:
            rows.append([ax])
    return [ax for row in rows for ax in sorted(row, key=lambda a: a.get_position().x0)]


def legends(fig: Figure) -> list:
    return [*(ax.get_legend() for ax in fig.axes if ax.get_legend()), *fig.legends]


def data_points(ax: Axes) -> np.ndarray:
    """Display coordinates ``(n, 2)`` of every plotted point (lines, markers, error bars,
    band vertices) that lies inside the axes."""
    parts = [line.get_transform().transform(line.get_xydata())
             for line in ax.lines if line.get_visible()]
    for coll in ax.collections:
        if not coll.get_visible():
            continue
        if len(coll.get_offsets()) and not isinstance(coll, PolyCollection):
            parts.append(coll.get_offset_transform().transform(coll.get_offsets()))
        parts += [coll.get_transform().transform(p.vertices) for p in coll.get_paths()
                  if len(p.vertices)]
    points = np.concatenate(parts) if parts else np.empty((0, 2))
    points = points[np.isfinite(points).all(axis=1)]
    box = ax.bbox
    inside = ((points[:, 0] >= box.x0) & (points[:, 0] <= box.x1)
              & (points[:, 1] >= box.y0) & (points[:, 1] <= box.y1))
    return points[inside]


def drawn(artist, ax: Axes) -> bool:
    """The artist is visible and has at least one finite point inside its axes."""
    if not artist.get_visible() or artist.get_alpha() == 0:
        return False
    if isinstance(artist, Line2D):
        xy = artist.get_transform().transform(artist.get_xydata())
    elif hasattr(artist, "get_paths"):
        xy = np.concatenate([artist.get_transform().transform(p.vertices)
                             for p in artist.get_paths()] or [np.empty((0, 2))])
        if len(artist.get_offsets()) and not isinstance(artist, PolyCollection):
            xy = artist.get_offset_transform().transform(artist.get_offsets())
    else:  # a patch
        xy = artist.get_transform().transform(artist.get_path().vertices)
    xy = xy[np.isfinite(xy).all(axis=1)]
    return bool(len(xy)) and bool(((xy[:, 0] >= ax.bbox.x0 - 1) & (xy[:, 0] <= ax.bbox.x1 + 1)
                                   & (xy[:, 1] >= ax.bbox.y0 - 1)
                                   & (xy[:, 1] <= ax.bbox.y1 + 1)).any())


def test_every_panel_has_a_title_with_a_unique_letter_in_order(recorded_figures):
    for name, fig in recorded_figures.items():
        panels = reading_order(fig)
        titles = [ax.get_title() for ax in panels]
        assert all(titles), (name, titles)
        if len(panels) > 1:
            letters = [LETTER.match(t).group(1) if LETTER.match(t) else t for t in titles]
            assert letters == list("abcdefghij"[:len(panels)]), (name, titles)


def test_no_legend_box_contains_a_plotted_point(recorded_figures):
    for name, fig in recorded_figures.items():
        renderer = fig.canvas.get_renderer()
        found = legends(fig)
        assert found, name
        for leg in found:
            box = leg.get_window_extent(renderer)
            for ax in fig.axes:
                pts = data_points(ax)
                inside = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1)
                          & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1))
                assert not inside.any(), (name, ax.get_title(), pts[inside][:3])


def test_every_series_named_in_a_legend_is_drawn(recorded_figures):
    for name, fig in recorded_figures.items():
        for leg in legends(fig):
            for text in leg.get_texts():
                label = text.get_text()
                artists = [(a, ax) for ax in fig.axes
                           for a in [*ax.lines, *ax.collections, *ax.patches]
                           if a.get_label() == label]
                artists += [(child, ax) for ax in fig.axes for box in ax.containers
                            if box.get_label() == label for child in box.get_children()]
                assert artists, (name, label)
                assert any(drawn(a, ax) for a, ax in artists), (name, label)


def test_a_controller_looks_the_same_in_every_figure(recorded_figures):
    seen: dict[str, set] = {}
    for fig in recorded_figures.values():
        for ax in fig.axes:
            for line in ax.lines:
                for key, look in style.LOOKS.items():
                    if line.get_label() == look.label or line.get_label().startswith(
                            look.label + ":"):
                        seen.setdefault(key, set()).add(to_hex(line.get_color()))
    assert {"madqn_shield", "madqn_no_shield", "dqn", "kmoc", "target"} <= set(seen), seen
    assert all(colors == {to_hex(style.LOOKS[k].color)} for k, colors in seen.items()), seen


def test_the_target_is_drawn_above_every_path(recorded_figures):
    for name in ("fig07_trajectory", "fig09_payload_trajectory", "fig10_foam"):
        for ax in recorded_figures[name].axes:
            targets = [line for line in ax.lines if line.get_label() == "target"]
            paths = [line for line in ax.lines if line.get_label() != "target"]
            if targets:
                assert min(t.get_zorder() for t in targets) > max(p.get_zorder() for p in paths)


def test_seed_bands_stay_on_a_log_axis(summaries):
    """The range over seeds never reaches zero where the data do not (mean - std did)."""
    fig = figures.render("fig06_hw_training", summaries)
    bands = [c for ax in fig.axes if ax.get_yscale() == "log" for c in ax.collections]
    assert bands
    for band in bands:
        for path in band.get_paths():
            assert (path.vertices[:, 1] > 0).all()


def test_labels_read_the_payload_and_the_shape_from_the_summaries(summaries):
    payload = summaries["payload"]
    heavier = Summary(payload.steps.assign(payload_g=payload.steps["payload_g"].where(
        payload.steps["condition"].str.startswith("point/"), 20.0)), payload.episodes)
    titles = [ax.get_title() for ax in
              figures.render("fig09_payload_trajectory", {"payload": heavier}).axes]
    assert any("circle, 20 g" in t for t in titles), titles
    sweep = summaries["shield_sweep"]
    square = Summary(sweep.steps.assign(trajectory="square"), sweep.episodes)
    ax = figures.render("fig_shield_sensitivity", {"shield_sweep": square}).axes[0]
    assert "square" in ax.get_title() and "square" in ax.get_ylabel()


def test_open_loop_kmoc_is_drawn_when_present_and_skipped_when_absent(summaries):
    def entries(payload: Summary) -> list[str]:
        fig = figures.render("fig09_payload_trajectory", {"payload": payload})
        return [t.get_text() for leg in legends(fig) for t in leg.get_texts()]

    full = summaries["payload"]
    assert any(e.startswith("KMOC, open loop") for e in entries(full))
    closed_only = full.steps[full.steps["controller"] != "kmoc_open"]
    payload = Summary(closed_only, full.episodes[full.episodes["controller"] != "kmoc_open"])
    assert not any(e.startswith("KMOC, open loop") for e in entries(payload))
    steps, episodes = _track("payload", "circle/kmoc_open", "circle", 0.5, "kmoc_open", False,
                             trajectory="circle", payload_g=30.0)
    with_open = Summary(pd.concat([payload.steps, *steps], ignore_index=True),
                        pd.concat([payload.episodes, *episodes], ignore_index=True))
    labels = entries(with_open)
    opened = [i for i, e in enumerate(labels) if e.startswith("KMOC, open loop")]
    closed = [i for i, e in enumerate(labels) if e.startswith("KMOC, closed loop")]
    assert len(opened) == 1 and closed and closed[0] < opened[0] < labels.index("target")


def test_roles_follow_the_controller_and_shield_columns():
    assert style.role("madqn", True) == "madqn_shield"
    assert style.role("madqn", False) == "madqn_no_shield"
    assert style.role("kmoc_open", False) == "kmoc_open"
    assert [style.rank(k) for k in style.ORDER] == list(range(len(style.ORDER)))
    assert style.look("unknown").label == "unknown"
    assert [style.ramp(i, 3).color for i in range(3)] == list(style.RAMP)


def test_the_noisiest_series_is_drawn_first_and_lighter():
    quiet = pn.Series("a", style.look("madqn_shield"), "a", 0.4)
    noisy = pn.Series("b", style.look("madqn_no_shield"), "b", 1.2)
    order = pn.noisy_first([quiet, noisy])
    assert [s.condition for s, _, _ in order] == ["b", "a"]
    assert order[0][1] < order[1][1] and order[0][2] < order[1][2]
    tied = pn.noisy_first([quiet, pn.Series("c", quiet.look, "c", 0.4)])
    assert tied[-1][0].condition == "a"  # of equal noise, the legend's first lies on top
