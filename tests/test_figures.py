"""Figures from synthetic summaries (every file is written, skipped stages are skipped,
labels come from the summaries) and from the shipped recorded set (what a machine can
check of a figure a reader reads: panel letters, legends off the data, every legend
entry drawn, one look per controller). The synthetic summaries come from
``tests/synthetic.py``, shared with the table tests."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from synthetic import synthetic_summaries, track

from pipeline import figures
from pipeline.figures import panels as pn
from pipeline.figures import style
from pipeline.results.stage_frames import Summary, recorded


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


@pytest.mark.slow  # make check: every figure twice (make test draws each once above)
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
    # the probes (Jacobian, step response) run on the models and are never recorded
    unrecorded = {name for name, m in figures.FIGURES.items()
                  if m.STAGE in ("jacobian", "dynamics")}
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
    steps, episodes = track("payload", "circle/kmoc_open", "circle", 0.5, "kmoc_open", False,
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
