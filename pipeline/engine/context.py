"""The stage context handed to every stage's ``compute``: the config, the scratch
directory, the upstream entries, the stage's MCAP log and its frames (the engine builds it,
:mod:`pipeline.engine.runner`)."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from madqn.agents.base import Controller
from madqn.plant import Observation, Plant
from madqn.run import Condition, RunResult, reset_loop_time, run_stacked
from madqn.shield import OFF, ShieldConfig
from pipeline.engine import cores
from pipeline.engine.cache import Entry
from pipeline.engine.plants import make_plants, plant_source, robot_key
from pipeline.engine.progress import Progress
from pipeline.engine.progress import wanted as progress_wanted

log = logging.getLogger("pipeline")


def canonical(df: pd.DataFrame) -> pd.DataFrame:
    """Fixed column order and dtypes, so frames from parquet and from MCAP compare equal."""
    out = df.reset_index(drop=True).copy()
    for c in out.columns:
        s = out[c]
        if pd.api.types.is_bool_dtype(s):
            out[c] = s.astype(bool)
        elif pd.api.types.is_integer_dtype(s):
            out[c] = s.astype("int64")
        elif pd.api.types.is_float_dtype(s):
            out[c] = s.astype("float64")
        else:
            out[c] = s.astype(str)
    return out[sorted(out.columns)]


class TaggedRecorder:
    """Adds the condition columns to every row before it reaches the MCAP recorder, and
    counts the rows for the progress lines (``pipeline.engine.progress``)."""

    def __init__(self, recorder, tags: dict[str, Any], progress: Progress | None = None):
        self.recorder, self.tags, self.progress = recorder, tags, progress

    def on_step(self, row: dict, obs: Observation) -> None:
        self.recorder.on_step({**row, **self.tags}, obs)
        if self.progress is not None:
            self.progress.step()
        cores.poll()

    def on_episode(self, row: dict) -> None:
        self.recorder.on_episode({**row, **self.tags})
        if self.progress is not None:
            self.progress.episode()


@dataclass
class StageCondition:
    """A condition of a stage, its plants not yet built (:meth:`StageContext.condition`)."""

    tags: dict
    controller: Controller
    goal_mm: np.ndarray
    shield: ShieldConfig
    log_scene: dict | None
    plants: dict


@dataclass
class StageContext:
    """Handed to ``compute``: config, scratch directory, upstream entries, the logs.

    Set ``meta`` (JSON-able facts the figures need, such as contact windows) before the
    first call to :meth:`recorder`: it is written into the MCAP metadata too.
    """

    name: str
    cfg: DictConfig
    workdir: Path
    upstream: dict[str, Entry]
    key: str
    config: dict
    meta: dict = field(default_factory=dict)
    _steps: list = field(default_factory=list)
    _episodes: list = field(default_factory=list)
    _mcap: Any = None
    _plants: list = field(default_factory=list)

    def __post_init__(self) -> None:
        reset_loop_time()  # this stage's loops only (the manifest's loop_time_s)

    @property
    def seeds(self) -> list[int]:
        return [int(self.cfg.seed) + i for i in range(int(self.cfg.seeds))]

    def recorder(self, scene: dict | None = None, source: str | None = None,
                 total_episodes: int | None = None, total_steps: int | None = None,
                 **tags) -> TaggedRecorder:
        """A recorder for one condition; the stage's single MCAP file opens on first use.

        total_episodes, total_steps: the condition's size over all seeds, if known, for
        the progress lines' "done of total" and time left.
        """
        if self._mcap is None:
            from madqn.record import McapRecorder

            self._mcap = McapRecorder(
                self.workdir / "run.mcap", source=source or plant_source(self.cfg),
                metadata={"config": self.config, "cache_key": self.key, "stage": self.name,
                          "meta": self.meta, **self._robot()}, scene=scene,
                viz_every=int(self.cfg.cache.viz_every))
        progress = (Progress(self.name, str(tags.get("condition", "")), total_episodes,
                             total_steps) if progress_wanted() else None)
        return TaggedRecorder(self._mcap, {"stage": self.name, **tags}, progress)

    def _robot(self) -> dict:
        """The served robot for the log's metadata (``robot_key``; a stage that reads no
        plant, such as sim_train on the CC model, has none: its config holds only the
        plant's volatile keys)."""
        return robot_key(self.cfg) if "kind" in self.cfg.get("plant", {}) else {}

    def plants(self, **condition) -> list[Plant]:
        """One plant per seed for a condition (``make_plants`` keywords).

        The previous condition's plants are closed first: a remote robot takes one
        controlling client at a time.
        """
        self.close_plants()
        self._plants = make_plants(self.cfg, len(self.seeds), **condition)
        return self._plants

    def close_plants(self) -> None:
        for p in self._plants:
            timing = getattr(p, "timing", None)  # a robot link's (madqn.hardware.guard)
            if timing is not None and \
                    timing.max_gap_s > self.meta.get("link_worst_gap_ms", 0.0) / 1000:
                self.meta["link_worst_gap_ms"] = round(1000 * timing.max_gap_s, 1)
                self.meta["link_worst_gap_where"] = timing.max_gap_where
            if timing is not None and timing.stalls:  # the guard's stops
                self.meta["link_stalls"] = self.meta.get("link_stalls", 0) + len(timing.stalls)
            p.close()
        self._plants = []

    def condition(self, tags: dict, controller: Controller, goal_mm, shield: ShieldConfig = OFF,
                  log_scene: dict | None = None, **plants) -> StageCondition:
        """One condition for :meth:`run`: its tags (``condition`` and the columns), the
        controller, the target (2,) or path (T, 2), the shield, the scene description for
        the log's 3D view, and the ``make_plants`` keywords of its plants (built when it
        runs)."""
        return StageCondition(dict(tags), controller, np.asarray(goal_mm, dtype=float), shield,
                              log_scene, plants)

    def run(self, run: Callable[..., RunResult], conditions: list[StageCondition],
            **common) -> None:
        """Run conditions (``run_episodes`` or ``run_trajectory`` with keywords ``common``)
        and keep each result under its tags. Local plants run stacked, ``stack_slots`` seed
        slots a pass (same numbers as one by one: ``madqn.run.run_stacked``); a remote
        robot runs them one at a time, one connection each."""
        one_by_one = self.cfg.plant.kind == "remote"
        groups = [[c] for c in conditions] if one_by_one else [conditions]
        for group in groups:
            self.close_plants()
            stacked = []
            for c in group:
                plants = make_plants(self.cfg, len(self.seeds), **c.plants)
                self._plants += plants
                stacked.append(Condition(plants, c.controller, c.goal_mm, c.shield,
                                         self.recorder(scene=c.log_scene, **c.tags), self.seeds))
            results = run_stacked(run, stacked, max_slots=int(self.cfg.stack_slots), **common)
            for c, res in zip(group, results, strict=True):
                self.add(res, **c.tags)
        self.close_plants()

    def add(self, result: RunResult, **tags) -> RunResult:
        """Keep a run's frames, tagged with its condition columns."""
        tags = {"stage": self.name, **tags}
        for frame, store in ((result.steps, self._steps), (result.episodes, self._episodes)):
            frame = frame.copy()
            for k, v in tags.items():
                if k not in frame.columns:
                    frame[k] = v
            store.append(frame)
        return result

    def abort(self) -> None:
        """After a failed ``compute``: disconnect the robot and finish the log, so that the
        run's MCAP (kept as ``<key>.failed.mcap``) has its summary and footer and standard
        readers open it; the frames are dropped. Never raises: the run's own error is the
        one to report."""
        for step in (self.close_plants, self._mcap.close if self._mcap else None):
            try:
                if step is not None:
                    step()
            except Exception as exc:  # noqa: BLE001 (the failure being reported comes first)
                log.warning("[%s] after the failure: %s: %s", self.name, type(exc).__name__, exc)

    def finish(self, meta: dict | None) -> dict:
        """Write the frames and close the log; returns the manifest body."""
        self.close_plants()
        if "link_worst_gap_ms" in self.meta:
            log.info("[%s] robot link: longest silence while commanded %.1f ms (%s)", self.name,
                     self.meta["link_worst_gap_ms"], self.meta["link_worst_gap_where"])
        if self.meta.get("link_stalls"):
            log.warning("[%s] robot link: the loop stalled %d times; each time the robot was "
                        "told to hold (stop) before its watchdog", self.name,
                        self.meta["link_stalls"])
        if meta and self._mcap is not None:
            raise ValueError(f"stage {self.name} returned meta {sorted(meta)} after its log "
                             "was opened; set ctx.meta before the first recorder() call")
        if self._mcap is not None:
            self._mcap.set_condition_order(list(dict.fromkeys(
                str(f["condition"].iloc[0]) for f in self._steps
                if "condition" in f.columns and len(f))))
            self._mcap.close()
        self.meta.update(meta or {})
        steps = canonical(pd.concat(self._steps, ignore_index=True)) if self._steps else None
        if steps is not None:
            steps.to_parquet(self.workdir / "summary.parquet", index=False)
            canonical(pd.concat(self._episodes, ignore_index=True)).to_parquet(
                self.workdir / "episodes.parquet", index=False)
        return {"meta": self.meta, "config": self.config,
                "rows": 0 if steps is None else len(steps),
                "loop_time_s": {k: round(v, 3) for k, v in reset_loop_time().items()}}
