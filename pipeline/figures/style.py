"""One look for every figure: IEEE sizes, fonts, a colour and line style per controller
and condition, the legend order, legends outside the data, layout and saving.

Colours are Okabe-Ito (safe for the common colour-vision deficiencies); each series also
has its own line style and marker, so the figures read in greyscale. Figures are drawn on
the non-interactive Agg canvas (no pyplot, no global backend state).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.ticker import FormatStrFormatter, LogLocator, MaxNLocator, NullFormatter
from matplotlib.transforms import ScaledTranslation

from pipeline.results.stage_frames import Summary

log = logging.getLogger(__name__)

COLUMN_IN = 3.5  # IEEE single column
DOUBLE_IN = 7.16  # IEEE double column
DPI = 200

RC = {
    "font.size": 8, "axes.labelsize": 8, "axes.titlesize": 8, "legend.fontsize": 6.5,
    "legend.title_fontsize": 6.5,
    "xtick.labelsize": 7.5, "ytick.labelsize": 7.5, "lines.linewidth": 1.0,
    "axes.linewidth": 0.6, "legend.frameon": False, "axes.grid": True, "grid.alpha": 0.3,
    "grid.linewidth": 0.4, "legend.handlelength": 1.8, "legend.columnspacing": 1.2,
    "legend.borderaxespad": 0.2, "pdf.fonttype": 42, "ps.fonttype": 42,
    "font.family": "DejaVu Sans",
}

# Okabe-Ito
BLUE, VERMILLION, GREEN, ORANGE, PURPLE, SKY = (
    "#0072B2", "#D55E00", "#009E73", "#E69F00", "#CC79A7", "#56B4E9")
NAVY = "#003B5C"  # the dark end of the blue ramp
INK = "#1A1A1A"  # target, reference lines
GREY = "0.45"  # non-controller data (contact force)
SHADE = "0.88"  # time windows (rod contact)


@dataclass(frozen=True)
class Look:
    """How one series is drawn: colour, line style, marker and legend label."""

    color: str
    linestyle: Any
    marker: str
    label: str


# one look per controller and condition, in the fixed legend order
LOOKS: dict[str, Look] = {
    "madqn_shield": Look(BLUE, "-", "o", "MADQN, shield"),
    "madqn_no_shield": Look(VERMILLION, (0, (4, 1.2)), "s", "MADQN, no shield"),
    "dqn": Look(GREEN, (0, (5, 1.2, 1.2, 1.2)), "^", "single DQN"),
    "kmoc": Look(PURPLE, (0, (1.5, 0.8)), "D", "KMOC, closed loop"),
    "kmoc_2d": Look(PURPLE, (0, (3, 1, 1, 1)), "P", "KMOC, 2-D loop"),
    "kmoc_open": Look(ORANGE, (0, (6, 1.5, 1.5, 1.5, 1.5, 1.5)), "v", "KMOC, open loop"),
    "target": Look(INK, (0, (3, 2)), "", "target"),
}
ORDER = tuple(LOOKS)
TARGET_WIDTH = 0.7
TARGET_Z = 10  # the target is drawn above every path
LIGHT_ALPHA = 0.8  # the noisiest series of a panel is drawn first, lighter and thinner
LIGHT_WIDTH = 0.5
BAND_ALPHA = 0.2
# ordered conditions of one controller (payload masses, shield beta): light to dark blue
RAMP = (SKY, BLUE, NAVY)
RAMP_STYLES = ("-", (0, (4, 1.2)), (0, (5, 1.2, 1.2, 1.2)))
RAMP_MARKERS = ("o", "s", "^")
# categories without an order (experiments of the scatter)
CATEGORIES = (BLUE, VERMILLION, GREEN, ORANGE, PURPLE, SKY, INK, GREY)
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def role(controller: str, shield: bool) -> str:
    """The look's key of a controller under a shield setting (MADQN is split by shield)."""
    if controller == "madqn":
        return "madqn_shield" if shield else "madqn_no_shield"
    return controller


def look(key: str) -> Look:
    """The look of ``key`` (a role of ``LOOKS``); unknown roles get a grey look."""
    return LOOKS.get(key, Look(GREY, "-", "o", key))


def rank(key: str) -> int:
    """Position of a role in the legend order (unknown roles last)."""
    return ORDER.index(key) if key in ORDER else len(ORDER)


def ramp(i: int, n: int) -> Look:
    """The ``i``-th of ``n`` ordered conditions of one controller (label left empty)."""
    j = 0 if n <= 1 else round(i * (len(RAMP) - 1) / (n - 1))
    return Look(RAMP[j], RAMP_STYLES[i % len(RAMP_STYLES)], RAMP_MARKERS[i % len(RAMP_MARKERS)],
                "")


def canvas(width_in: float, height_in: float) -> Figure:
    """An empty figure on the Agg canvas with constrained layout."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def figure(width_in: float, height_in: float, nrows: int = 1, ncols: int = 1,
           **subplot_kw: Any) -> tuple[Figure, np.ndarray]:
    """A figure on the Agg canvas and its axes as a 2-D array."""
    fig = canvas(width_in, height_in)
    return fig, fig.subplots(nrows, ncols, squeeze=False, **subplot_kw)


def legend_below(ax: Axes, ncol: int = 1, order: Sequence[str] = (),
                 **kwargs: Any) -> Legend | None:
    """A legend under the axes' x label (placed by ``finish``): labels in ``order``
    first, then the others as drawn, the target last; None when nothing is labelled."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    last = [*order, *(lb for lb in labels if lb not in order and lb != "target"), "target"]
    pairs = sorted(zip(handles, labels, strict=True), key=lambda p: last.index(p[1]))
    leg = ax.legend([h for h, _ in pairs], [lb for _, lb in pairs], loc="upper center",
                    bbox_to_anchor=(0.5, 0.0), ncol=ncol, **kwargs)
    leg.below = True  # read by finish()
    return leg


def figure_legend(fig: Figure, axes: Sequence[Axes], ncol: int = 4) -> Legend | None:
    """One legend above all panels for the series of ``axes`` (unique labels, first seen)."""
    seen: dict[str, Any] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, handle)
    if not seen:
        return None
    return fig.legend(list(seen.values()), list(seen), loc="outside upper center", ncol=ncol)


def _place_below(fig: Figure) -> None:
    """Move each ``legend_below`` legend just under its axes' tick and axis labels."""
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None or not getattr(leg, "below", False):
            continue
        drop_px = ax.bbox.y0 - ax.xaxis.get_tightbbox(renderer).y0
        drop_in = max(drop_px, 0.0) / fig.dpi + 0.03
        leg.set_bbox_to_anchor((0.5, 0.0), transform=ax.transAxes + ScaledTranslation(
            0.0, -drop_in, fig.dpi_scale_trans))


def finish(fig: Figure) -> Figure:
    """Place the legends under their axes, solve the layout around them, then freeze it
    (both saved files share it and it is not solved again)."""
    # the drop under an x axis is its labels' height, which the layout does not change
    _place_below(fig)
    fig.draw_without_rendering()
    fig.set_layout_engine("none")
    return fig


def save(fig: Figure, out_dir: str | Path, name: str) -> list[Path]:
    """Write ``name.png`` (200 dpi) and ``name.pdf`` without timestamps; return both paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    png, pdf = out / f"{name}.png", out / f"{name}.pdf"
    fig.savefig(png, dpi=DPI, metadata={"Software": None})
    fig.savefig(pdf, metadata={"CreationDate": None, "ModDate": None})
    return [png, pdf]


Draw = Callable[[Any], Figure | None]


def render(summaries: Mapping[str, Summary], stage: str | None, name: str,
           draw: Draw) -> Figure | None:
    """The finished figure drawn from ``summaries[stage]`` (all summaries when ``stage``
    is None) in the paper style; None with a logged note when the stage is missing."""
    if stage is not None and stage not in summaries:
        log.warning("%s skipped: no %s summary", name, stage)
        return None
    with matplotlib.rc_context(RC):
        fig = draw(summaries if stage is None else summaries[stage])
        return None if fig is None else finish(fig)


def maker(name: str, stage: str | None, draw: Draw) -> Callable[..., list[Path]]:
    """A module's ``make(summaries, out_dir) -> [png, pdf]`` (``[]`` when skipped)."""

    def make(summaries: Mapping[str, Summary], out_dir: str | Path) -> list[Path]:
        fig = render(summaries, stage, name, draw)
        if fig is None:
            return []
        with matplotlib.rc_context(RC):
            return save(fig, out_dir, name)

    make.__doc__ = f"Draw {name} and write it as PNG and PDF under ``out_dir``."
    return make


def integer_x(ax: Axes) -> None:
    """Integer ticks on x (episodes, trials)."""
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def log_y(ax: Axes) -> None:
    """Log y axis labelled at 1, 2 and 5 times powers of ten, in plain decimals."""
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
    ax.yaxis.set_minor_formatter(NullFormatter())


def reference(ax: Axes, y: float, label: str | None = None) -> None:
    """A thin dotted horizontal reference line (a threshold)."""
    ax.axhline(y, color=INK, linestyle=":", linewidth=0.8, zorder=TARGET_Z, label=label)


def mm(value: float) -> str:
    """A length for a legend: two decimals below 10 mm, else three significant digits."""
    return f"{value:.2f}" if abs(value) < 10 else f"{value:.3g}"
