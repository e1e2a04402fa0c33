"""Beyond the paper: what moves KMOC's four observations (readings item 22), the emulators'
total Sobol indices per input over the prior, in mm and (second reading) of log m, with
each input's length scale. Reads only ``figures/consistent_emulated.csv``. A module of
its own rather than a panel of ``fig_consistent``: that module is in the consistent
stage's code fingerprint, and a panel there would rerun the stage's collecting run."""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd

from pipeline.figures import style

NAME = "fig_consistent_sobol"
SHOWN = 0.01  # inputs whose total index reaches this for some observation are drawn


def matrix(summary: pd.DataFrame, quantity: str) -> pd.DataFrame:
    """The ``quantity`` of the sensitivity rows as an (input x observation) table."""
    rows = summary[(summary["section"] == "sensitivity") & (summary["quantity"] == quantity)]
    return rows.pivot(index="input", columns="observation", values="value")


def make(summary: pd.DataFrame, out_dir: str | Path) -> list[Path]:
    """Draw the indices into ``out_dir`` (PNG and PDF); nothing when there are none."""
    total, total_log = matrix(summary, "sobol_total"), matrix(summary, "sobol_total_log")
    if total.empty:
        return []
    scale = matrix(summary, "length_scale")
    shown = total.index[(np.maximum(total.max(axis=1), total_log.max(axis=1)) >= SHOWN)]
    order = total.loc[shown].max(axis=1).sort_values(ascending=False).index
    sens = summary[summary["section"] == "sensitivity"]
    obs = list(dict.fromkeys(sens["observation"]))  # the observations file's order
    with matplotlib.rc_context(style.RC):
        fig, axes = style.figure(style.DOUBLE_IN, 0.16 * len(order) + 1.2, 1, 2, sharey=True)
        for ax, (title, tab) in zip(axes[0], (("total index, RMS in mm", total),
                                              ("total index, log RMS (second reading)",
                                               total_log)), strict=True):
            img = tab.loc[order, obs].to_numpy(float)
            im = ax.imshow(np.clip(img, 0, 1), cmap="viridis", vmin=0, vmax=1,
                           aspect="auto")
            for (i, j), v in np.ndenumerate(img):
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=4.5,
                        color="white" if v < 0.5 else "black")
            ax.set_xticks(range(len(obs)), [o.replace("_kmoc", "") for o in obs],
                          rotation=20, fontsize=5)
            ax.set_yticks(range(len(order)),
                          [f"{n} (l {scale.loc[n].min():.2g})" for n in order], fontsize=5)
            ax.set_title(title, fontsize=6)
            ax.grid(False)
        fig.colorbar(im, ax=axes[0, -1], shrink=0.8, label="total Sobol index")
        fig.suptitle("What moves the observations: the emulators' total Sobol indices over "
                     "the prior (l: the smallest length scale, unit ranges)", fontsize=7)
        return style.save(fig, out_dir, NAME)


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[2]
    src = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "figures/consistent_emulated.csv"
    print(make(pd.read_csv(src), src.parent))
