"""Stage summaries: what figures and tables read, from the cache or from recorded MCAP.

A summary is the per-step frame, the per-episode frame and the stage's metadata. The
same frames come out of ``summary.parquet`` / ``episodes.parquet`` in a cache entry and
out of the entry's ``run.mcap``, so figures drawn from recorded runs equal those drawn
from the runs that wrote them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.engine.cache import Entry
from pipeline.engine.context import canonical
from pipeline.engine.registry import DATA_STAGES  # noqa: F401 - re-exported for readers


@dataclass
class Summary:
    steps: pd.DataFrame
    episodes: pd.DataFrame
    meta: dict = field(default_factory=dict)


def with_episode_error(episodes: pd.DataFrame) -> pd.DataFrame:
    """Add ``episode_error_mm``, the one per-episode error every metric and figure reads:
    ``tail_error_mm`` (the mean error of the episode's last 10 steps, docs/readings.md
    item 4) where the run logged it, else ``final_error_mm`` (logs from before it)."""
    source = "tail_error_mm" if "tail_error_mm" in episodes.columns else "final_error_mm"
    if source not in episodes.columns:
        return episodes
    return episodes.assign(episode_error_mm=episodes[source].astype("float64"))


def from_entry(entry: Entry) -> Summary:
    """Summary of a cached data stage."""
    return Summary(canonical(pd.read_parquet(entry.file("summary.parquet"))),
                   canonical(with_episode_error(pd.read_parquet(entry.file("episodes.parquet")))),
                   entry.manifest.get("meta", {}))


def from_mcap(path: str | Path) -> tuple[str, Summary]:
    """``(stage, summary)`` read back from a stage's MCAP log."""
    from madqn.record import read_episodes, read_metadata, read_steps

    meta = read_metadata(path)
    stage = meta.get("stage")
    if stage not in DATA_STAGES:
        raise ValueError(f"{path}: metadata names no data stage (stage={stage!r})")
    extra = meta.get("meta", "{}")
    extra = json.loads(extra) if isinstance(extra, str) else extra
    order = meta.get("condition_order")
    return stage, Summary(canonical(_in_order(read_steps(path), order)),
                          canonical(with_episode_error(_in_order(read_episodes(path), order))),
                          extra)


def _in_order(frame: pd.DataFrame, conditions: list[str] | None) -> pd.DataFrame:
    """Rows grouped by condition in the recorded ``order`` (stacked conditions interleave
    in the log), each condition's rows in the order written; as read without one."""
    if not conditions or "condition" not in frame.columns:
        return frame
    rank = frame["condition"].map({c: i for i, c in enumerate(conditions)})
    if rank.isna().any():
        raise ValueError(f"log rows of conditions {sorted(set(frame['condition'][rank.isna()]))} "
                         "missing from its recorded order")
    return frame.iloc[np.argsort(rank.to_numpy(), kind="stable")].reset_index(drop=True)


def recorded(directory: str | Path) -> dict[str, Summary]:
    """Every recorded stage under ``directory`` (one MCAP file per stage run)."""
    files = sorted(Path(directory).glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"no recorded runs (*.mcap) under {directory}; run `make record`")
    out: dict[str, Summary] = {}
    for f in files:
        stage, summary = from_mcap(f)
        if stage in out:
            raise ValueError(f"two recorded runs for stage {stage!r} under {directory}")
        out[stage] = summary
    return out
