"""What every stage shares: the stage context (logging to MCAP and frames), and the
factories that turn config nodes into plants, controllers, shields and paths."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml
from omegaconf import DictConfig, OmegaConf

from madqn.agents.base import Controller
from madqn.plant import Observation, Plant, make_plant
from madqn.run import Condition, RunResult, reset_loop_time, run_stacked
from madqn.shield import OFF, ShieldConfig
from madqn.task import make_trajectory
from pipeline.engine import cores
from pipeline.engine.cache import Entry
from pipeline.engine.config import controller_kinds
from pipeline.engine.progress import Progress
from pipeline.engine.progress import wanted as progress_wanted
from pipeline.results.stage_frames import canonical

log = logging.getLogger("pipeline")
# the twin's effect parameters (madqn.robot.effects.EffectsConfig)
EFFECT_KEYS = ("delay_steps", "latency_ms", "backlash_mm", "capstan_mu", "noise_mm", "bias_mm",
               "dropout_p")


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


# -- factories -------------------------------------------------------------------------
def plant_source(cfg: DictConfig, model: str | None = None) -> str:
    kind = cfg.plant.kind
    return "remote" if kind == "remote" else ("cc" if kind == "cc" else model or cfg.robot.model)


def make_plants(cfg: DictConfig, n: int, model: str | None = None, params: dict | None = None,
                payload_g: float = 0.0, scene: str = "free", **scene_params) -> list[Plant]:
    """``n`` plants of the configured kind for one condition of an experiment.

    model: the simulated robot (``twin`` or ``nitinol``; default ``cfg.robot.model``).
    params: robot parameters (default ``cfg.robot.params``).
    payload_g (g), scene and scene_params: the condition; a remote robot is asked for the
    same payload and scene keyword arguments as a local one (nitinol: payload only), the
    robot's own parameters stay the server's.
    """
    kind = cfg.plant.kind
    model = model or cfg.robot.model
    if kind == "remote":
        from dataclasses import asdict, is_dataclass

        if n != 1:
            raise ValueError("plant=remote drives one physical robot: run with seeds=1")
        remote: dict[str, Any] = {"payload_g": float(payload_g)}
        if model == "twin":
            sp = {**scene_kwargs(cfg, scene), **scene_params}
            if is_dataclass(sp.get("foam")):  # Foam goes over the wire as a dict of its fields
                sp["foam"] = asdict(sp["foam"])
            remote.update(scene=scene, scene_params=sp)
        return [make_plant("remote", **remote_link(cfg), **remote)]
    if kind == "cc":
        if payload_g or scene != "free":
            log.warning("plant=cc models no loads: payload %s g and scene %r ignored", payload_g,
                        scene)
        return [make_plant("cc") for _ in range(n)]
    if kind != "twin":
        raise ValueError(f"unknown plant kind {kind!r}; valid names: cc, remote, twin")
    kw = dict(params if params is not None else OmegaConf.to_container(cfg.robot.params))
    if model == "twin" and cfg.robot.get("calibration"):  # explicit params win
        kw = {**calibrated_params(cfg), **kw}
    kw.update(twin_effects(cfg) if model == "twin" else {})
    kw["payload_g"] = float(payload_g)
    if model == "twin":
        kw.update({"scene": scene, **scene_kwargs(cfg, scene), **scene_params})
    return [make_plant(model, **kw) for _ in range(n)]


def remote_link(cfg: DictConfig) -> dict[str, Any]:
    """The ``RemotePlant`` keywords of the link to ``cfg.plant`` (address, token, TLS,
    timeouts)."""
    p = cfg.plant
    return {"host": p.host, "port": p.port, "token": p.token, "tls_ca": p.tls_ca,
            "tls_fingerprint": p.tls_fingerprint, "connect_timeout_s": p.connect_timeout_s,
            "read_timeout_s": p.read_timeout_s, "scene_check": p.scene_check}


# the identity of each robot this process asked (link keywords -> RemotePlant.identity)
_ROBOTS: dict[tuple, dict] = {}


def robot_key(cfg: DictConfig) -> dict:
    """``{"served_robot": identity}`` for a remote plant, else ``{}``: the robot's hello
    (name, serial, segment length, calibration hash, limits) keys a remote stage's cache.

    Read before the cache is looked at: a result measured on one robot is never served
    for another, and no robot listening is a :class:`ConnectionError` (the pipeline's
    two-line error), never a cached result. Asked once per process and link.
    """
    if cfg.plant.kind != "remote":
        return {}
    link = remote_link(cfg)
    key = tuple(sorted(link.items()))
    if key not in _ROBOTS:
        plant = make_plant("remote", **link, stall_s=None)  # a hello only: nothing to guard
        try:
            plant.connect()
            _ROBOTS[key] = plant.identity
        finally:
            plant.close()
    return {"served_robot": _ROBOTS[key]}


def scene_description(cfg: DictConfig, scene: str, **scene_params) -> dict:
    """The twin's JSON description of a scene (foam, rod) for the 3D view of the log."""
    plant = make_plant("twin", **{"scene": scene, **scene_kwargs(cfg, scene), **scene_params})
    plant.reset(seed=0)
    return plant.describe_scene()


def twin_effects(cfg: DictConfig) -> dict:
    """The twin's effect keywords; a declared but unset (null) value keeps what the robot
    parameters or a calibration give."""
    kw = {"effects": bool(cfg.effects.enabled)}
    kw.update({k: v for k, v in OmegaConf.to_container(cfg.effects.params).items()
               if v is not None})
    return kw


def scene_kwargs(cfg: DictConfig, scene: str) -> dict:
    """Twin keyword arguments for a scene; empty config values keep the twin's defaults."""
    kw: dict[str, Any] = {}
    if cfg.scene.gravity is not None:
        kw["gravity"] = tuple(cfg.scene.gravity)
    if scene == "foam" and cfg.scene.foam:
        from madqn.robot.scene import Foam

        kw["foam"] = Foam(**OmegaConf.to_container(cfg.scene.foam))
    if scene == "rod":
        kw.update(OmegaConf.to_container(cfg.scene.rod))
    return kw


def make_controller(agent: DictConfig, n_seeds: int, seeds: list[int],
                    geometry: dict | None = None) -> Controller:
    """A controller for ``n_seeds`` from an agent config node, through ``CONTROLLERS``.

    The node's fields are the kind's hyperparameters (``pipeline.engine.config.agent_schema``);
    ``None`` keeps the controller's default. geometry: the driven robot's values of the
    controller's ``robot_params`` (KMOC's CC model ``length_mm``/``r_mm``; default: the
    controller's own, the nylon robot).
    """
    from madqn.agents import CONTROLLERS
    from madqn.agents import make_controller as build

    controller_kinds()  # a third-party controller's module is imported in this process too
    a = OmegaConf.to_container(agent, resolve=True)
    kind = a.pop("kind")
    params = {k: v for k, v in a.items() if v is not None}
    if kind in CONTROLLERS:  # the model's geometry is the driven robot's
        params.update({k: v for k, v in (geometry or {}).items()
                       if k in CONTROLLERS[kind].robot_params})
    return build(kind, n_seeds=n_seeds, seed=seeds, **params)


def kmoc_baselines(cfg: DictConfig, n_seeds: int, seeds: list[int],
                   geometry: dict | None = None) -> list[tuple[str, Controller]]:
    """KMOC in both readings (docs/readings.md item 9), from ``cfg.baseline_kmoc``:
    ``[("kmoc", closed loop on the measured tip), ("kmoc_open", the CC inverse)]``."""
    out = []
    for kind in ("kmoc", "kmoc_open"):
        node = OmegaConf.merge(cfg.baseline_kmoc, {"kind": kind})
        out.append((kind, make_controller(node, n_seeds, seeds, geometry)))
    return out


def termination(cfg: DictConfig) -> str:
    """The configured reading of the arrival rule (``task.termination``)."""
    return str(cfg.task.termination)


def shield_on(cfg: DictConfig) -> ShieldConfig:
    """The configured shield, switched on (stages that compare on and off use this)."""
    s = OmegaConf.to_container(cfg.shield)
    s["enabled"] = True
    return ShieldConfig(**s)


def path_of(spec: DictConfig | dict, **override) -> np.ndarray:
    spec = dict(OmegaConf.to_container(spec) if isinstance(spec, DictConfig) else spec)
    spec.update(override)
    return make_trajectory(spec.pop("name"), **spec)


def load_checkpoint(source: Entry | Path, name: str) -> Controller:
    """A fresh copy of a trained controller: from an upstream stage's entry, or from a
    directory (the stage's own workdir, for what it has just trained)."""
    path = source.file(f"{name}.pt") if isinstance(source, Entry) else Path(source) / f"{name}.pt"
    controller_kinds()
    try:
        return Controller.load(path)
    except Exception as exc:  # torch's errors for a damaged file do not name it
        raise RuntimeError(f"cannot load the checkpoint {path} ({type(exc).__name__}: {exc}); "
                           f"delete {path.parent} to recompute it") from exc


def after_hw_train(cfg: DictConfig) -> list[str]:
    """``upstream`` of the experiments that test the robot-trained policy."""
    return ["hw_train"]


def trained_policy(ctx: StageContext) -> Controller:
    """A fresh copy of the policy ``hw_train`` trained (``agent.kind``), per condition."""
    return load_checkpoint(ctx.upstream["hw_train"], ctx.cfg.agent.kind)


def calibrated_params(cfg: DictConfig) -> dict:
    """Twin keywords from ``robot.calibration`` (a calibration.yaml); effect values are
    dropped when ``effects.enabled`` is false."""
    data = yaml.safe_load(Path(cfg.robot.calibration).read_text())
    params = dict(data["params"])
    if not cfg.effects.enabled:
        params = {k: v for k, v in params.items() if k not in EFFECT_KEYS}
    return params
