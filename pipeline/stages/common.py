"""What the stages share beyond the engine's stage context: the factories that turn
config nodes into controllers, shields and paths, and the trained policy of ``hw_train``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from madqn.agents.base import Controller
from madqn.shield import ShieldConfig
from madqn.task import make_trajectory
from pipeline.engine.cache import Entry
from pipeline.engine.config import controller_kinds
from pipeline.engine.context import StageContext


# -- factories -------------------------------------------------------------------------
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


# label -> change to cfg.baseline_kmoc; no feed-forward: at KMOC's gain of 1 it is the 2-D
# loop, and KMOC's references describe none (docs/readings.md item 14)
KMOC_READINGS = {"kmoc": {}, "kmoc_2d": {"model": "2d"}, "kmoc_open": {"kind": "kmoc_open"}}


def kmoc_baselines(cfg: DictConfig, n_seeds: int, seeds: list[int],
                   geometry: dict | None = None) -> list[tuple[str, Controller]]:
    """KMOC in every reading (docs/readings.md items 9, 14 and 16), from
    ``cfg.baseline_kmoc``: ``[("kmoc", its configured step, the 3-D one by default),
    ("kmoc_2d", the 2-D loop), ("kmoc_open", the CC inverse)]``.
    KMOC does not learn: each reading is its own condition, the learners' runs unchanged."""
    return [(label, make_controller(OmegaConf.merge(cfg.baseline_kmoc, change), n_seeds,
                                    seeds, geometry))
            for label, change in KMOC_READINGS.items()]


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
