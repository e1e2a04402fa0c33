"""The one list of pipeline stages, and the interface every stage module provides.

A stage is a module ``pipeline/stages/<name>.py`` (see :class:`StageModule`) and one
entry in :data:`STAGES`. ``conf/stage/<name>.yaml`` lets ``stage=<name>`` select it on
the command line; tests check that those files and this list agree.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from omegaconf import DictConfig


@runtime_checkable
class StageModule(Protocol):
    """What the runner reads from a stage module.

    CONFIG: dotted config keys the result depends on (they key the cache).
    upstream(cfg): names of the stages whose entries ``compute`` reads.
    compute(ctx): run the stage into ``ctx.workdir``; returns JSON-able meta (or None).
    Optional: ``key_extra(cfg) -> dict`` (more inputs that key the cache, e.g. file
    hashes), ``publish(entry, cfg) -> list[Path]`` (copy outputs out of the cache) and
    ``STRICT = False`` (compute sees the whole config, not only CONFIG: only for a stage
    whose key_extra keys every value it reads, as the robustness map's point keys do).
    """

    CONFIG: tuple[str, ...]
    upstream: Callable[[DictConfig], list[str]]
    compute: Callable[[Any], dict | None]


@dataclass(frozen=True)
class Stage:
    """A registered stage.

    data: its runs are logged (summaries, MCAP); figures and tables read only these.
    robot: what it drives: ``cc`` (the simulator), ``nylon`` (the hardware robot, or its
    twin), ``nitinol`` (the miniature robot), or ``None`` (it only reads summaries).
    cost_s: its rough compute time at the default sizes on a 2-core machine (the cold
    ``make figures`` at commit 5ce51ce, README "Speed"; foam's scaled by the 0.87 its
    row-run updates measured since); it only orders the parallel prefetch, longest path
    first, and changes no result.
    """

    name: str
    doc: str
    data: bool = True
    robot: str | None = "nylon"
    cost_s: float = 1.0


STAGES: dict[str, Stage] = {s.name: s for s in (
    Stage("sim_train", "Fig. 4: MADQN and DQN trained on the CC simulator", robot="cc",
          cost_s=370),
    Stage("hw_train", "Fig. 6: training on the robot", cost_s=265),
    Stage("trajectory", "Fig. 7: path tracking, shielded and not, against baselines",
          cost_s=85),
    Stage("payload", "Figs. 8-9: point and path tracking under tip payloads", cost_s=75),
    Stage("foam", "Fig. 10: contact with the foam", cost_s=275),
    Stage("collision", "Fig. 11: the rod pushing the robot mid-path", cost_s=190),
    Stage("nitinol", "Fig. 12: the miniature nitinol robot", robot="nitinol", cost_s=180),
    Stage("shield_sweep", "shield sensitivity to K and beta", cost_s=130),
    # probes the noiseless model itself, so it is not recorded from a robot
    Stage("jacobian", "the twin's Jacobian against the CC model's, per payload", robot=None),
    # probes the noiseless models too: MuJoCo's step response beside the twin's
    Stage("dynamics", "the tip's response to a cable step under the hung 30 g, both engines",
          robot=None, cost_s=5),
    Stage("figures", "every figure and the results tables", data=False, robot=None),
    Stage("tables", "the results tables alone", data=False, robot=None),
    # after figures (which writes the tables too): its files and index.html beside them
    Stage("report", "the report page index.html beside the figures and tables", data=False,
          robot=None),
    Stage("all", "the whole pipeline (the figures' outputs and the report page)", data=False,
          robot=None),
    # an identification run of any plant (docs/calibration.md): logged, but no figure reads it
    Stage("calibrate", "fit the twin's parameters to a robot", data=False, robot=None),
    # reruns the claims' stages at each end of each assumption's range (docs/models.md)
    Stage("robustness", "the robustness map: which claims hold under which assumptions",
          data=False, robot=None),
    # KMOC-only design points of the history match, then the claims on each member
    Stage("consistent", "the consistent twins: a history match on KMOC's reported RMS",
          data=False, robot=None),
)}

STAGE_NAMES: tuple[str, ...] = tuple(STAGES)
DATA_STAGES: tuple[str, ...] = tuple(s.name for s in STAGES.values() if s.data)
NYLON_STAGES: tuple[str, ...] = tuple(s.name for s in STAGES.values() if s.robot == "nylon")
# data stages that drive a robot, so their runs are logged to MCAP and can be recorded
RECORDED_STAGES: tuple[str, ...] = tuple(s.name for s in STAGES.values()
                                         if s.data and s.robot is not None)


def key_extra(mod: StageModule, cfg: DictConfig) -> dict:
    """The stage's optional extra cache inputs (empty when it declares none); a stage on
    a remote robot also keys by the robot's identity (``pipeline.engine.plants.robot_key``)
    unless its own ``key_extra`` gives ``served_robot`` (a recording names none)."""
    fn = getattr(mod, "key_extra", None)
    extra = fn(cfg) if fn is not None else {}
    if "plant" in mod.CONFIG and "served_robot" not in extra:
        from pipeline.engine.plants import robot_key

        extra = {**robot_key(cfg), **extra}
    return extra


def publish(mod: StageModule, entry: Any, cfg: DictConfig) -> Iterable[Path]:
    """Run the stage's optional ``publish`` (nothing when it declares none)."""
    fn = getattr(mod, "publish", None)
    return fn(entry, cfg) if fn is not None else ()
