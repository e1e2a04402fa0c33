"""Beyond the paper: the region the history match leaves (readings item 21), drawn as the
literature draws it: over 1-D projections (each input binned over its range) the minimum
implausibility and the fraction of points not implausible; over 2-D projections of the
inputs that pin most, the minimum implausibility per cell. Reads only the design table
(``consistent.csv``) and the inputs' ranges."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd

from madqn import history_match as hm
from pipeline.figures import style

NAME = "fig_consistent"
BINS = 8
PAIRS_OF = 4  # the 2-D panels pair the inputs whose 1-D minimum implausibility varies most
NI, IMAX = "#0072B2", "#D55E00"


def _bins(unit: np.ndarray) -> np.ndarray:
    return np.clip((unit * BINS).astype(int), 0, BINS - 1)


def profile(table: pd.DataFrame, inp: hm.Input) -> tuple[np.ndarray, np.ndarray]:
    """Per bin of ``inp``'s range: the minimum ``I_max`` and the fraction not implausible
    (NaN where a bin holds no point)."""
    b = _bins(inp.unscale(table[inp.name].to_numpy(float)))
    i_max, ok = table["I_max"].to_numpy(float), table["not_implausible"].to_numpy(bool)
    low = np.array([i_max[b == k].min() if (b == k).any() else np.nan for k in range(BINS)])
    frac = np.array([ok[b == k].mean() if (b == k).any() else np.nan for k in range(BINS)])
    return low, frac


def make(table: pd.DataFrame, inputs: Sequence[hm.Input], out_dir: str | Path) -> list[Path]:
    """Draw the 1-D and 2-D projections into ``out_dir`` (PNG and PDF); nothing when empty."""
    if table.empty:
        return []
    profiles = {inp.name: profile(table, inp) for inp in inputs}
    spread = {n: np.nanmax(p[0]) - np.nanmin(p[0]) for n, p in profiles.items()}
    top = sorted(inputs, key=lambda inp: -spread[inp.name])[:PAIRS_OF]
    pairs = [(a, b) for i, a in enumerate(top) for b in top[i + 1:]]
    ncol = 6
    rows_1d = math.ceil(len(inputs) / ncol)
    rows_2d = math.ceil(len(pairs) / ncol)
    with matplotlib.rc_context(style.RC):
        fig = style.canvas(style.DOUBLE_IN, 1.25 * (rows_1d + rows_2d) + 0.4)
        grid = fig.add_gridspec(rows_1d + rows_2d, ncol)
        centres = (np.arange(BINS) + 0.5) / BINS
        for k, inp in enumerate(inputs):
            ax = fig.add_subplot(grid[k // ncol, k % ncol])
            low, frac = profiles[inp.name]
            ax.plot(centres, low, color=IMAX, marker="o", ms=2)
            ax.axhline(hm.CUT, color="0.4", lw=0.6, ls="--")
            ax.set_ylim(bottom=0)
            twin = ax.twinx()
            twin.bar(centres, np.nan_to_num(frac), width=0.8 / BINS, color=NI, alpha=0.35)
            twin.set_ylim(0, 1)
            twin.tick_params(labelsize=5, labelright=k % ncol == ncol - 1 or k == len(inputs) - 1)
            twin.grid(False)
            ax.set_xticks([0, 1], [f"{inp.low:g}", f"{inp.high:g}"])
            ax.set_title(inp.name, fontsize=5)  # the name carries its unit
            ax.tick_params(labelsize=5)
        for k, (a, b) in enumerate(pairs):
            ax = fig.add_subplot(grid[rows_1d + k // ncol, k % ncol])
            ba = _bins(a.unscale(table[a.name].to_numpy(float)))
            bb = _bins(b.unscale(table[b.name].to_numpy(float)))
            img = np.full((BINS, BINS), np.nan)
            for i_max, x, y in zip(table["I_max"].to_numpy(float), ba, bb, strict=True):
                img[y, x] = i_max if np.isnan(img[y, x]) else min(img[y, x], i_max)
            im = ax.imshow(img, origin="lower", extent=(0, 1, 0, 1), cmap="viridis_r",
                           vmin=0, vmax=max(2 * hm.CUT, float(np.nanmax(img))))
            ax.set_xticks([0, 1], [f"{a.low:g}", f"{a.high:g}"])
            ax.set_yticks([0, 1], [f"{b.low:g}", f"{b.high:g}"])
            ax.set_xlabel(a.name, fontsize=5.5)
            ax.set_ylabel(b.name, fontsize=5.5)
            ax.tick_params(labelsize=5)
            ax.grid(False)
        if pairs:
            fig.colorbar(im, ax=fig.axes[-1], shrink=0.8, label="min I_max")
        fig.suptitle(f"Minimum implausibility (line; cut {hm.CUT:g} dashed) and fraction not "
                     "implausible (bars) per input; minimum I_max over pairs", fontsize=7)
        return style.save(fig, out_dir, NAME)
