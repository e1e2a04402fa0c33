"""Typed schema of the pipeline configuration, registered in Hydra's ConfigStore.

Every group in ``conf/`` (robot, plant, effects, scene, agent, shield, stage, source) is
validated against one of these dataclasses, so a misspelt key or a wrong type stops the
run with a message that names the key. Values the paper does not fix are marked
"assumption" here and listed in the README's assumptions table.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from typing import Any, get_args, get_origin, get_type_hints

from hydra.core.config_store import ConfigStore

from madqn import history_match
from madqn.robot.mujoco_model import DynamicParams
from madqn.run import STACK_SLOTS
from madqn.shield import ShieldConfig
from madqn.task import TaskConfig


@dataclass
class StageConf:
    name: str = "all"  # one of pipeline.engine.registry.STAGE_NAMES


@dataclass
class RobotConf:
    """Which robot the hardware stages drive; ``params`` go to the plant constructor."""

    name: str = "nylon"  # nylon (8 mm, 16 disks) | nitinol (2.2 mm notched tube)
    model: str = "twin"  # simulated model for this robot: twin | nitinol
    params: dict[str, Any] = field(default_factory=dict)
    calibration: str | None = None  # a calibration.yaml (stage calibrate) for the twin


@dataclass
class PlantConf:
    """Where the robot lives: ``cc`` (ideal model), ``twin`` (embedded model), ``remote``."""

    kind: str = "twin"
    host: str = "127.0.0.1"  # remote only
    port: int = 5555
    token: str | None = None
    tls_ca: str | None = None  # PEM file the server's certificate must chain to (TLS)
    tls_fingerprint: str | None = None  # or/and its SHA-256 pin (TLS)
    connect_timeout_s: float = 2.0
    read_timeout_s: float = 1.0
    # false: a robot that cannot set a condition's scene runs in its own (logged)
    scene_check: bool = True
    # plant=mujoco only (conf/plant/mujoco.yaml): the dynamic twin's own parameters
    dynamic: DynamicConf | None = None


@dataclass
class EffectsConf:
    """Non-ideal effects of the hardware twin (DESIGN 3.2); ``enabled=false`` is statics only."""

    enabled: bool = True
    params: dict[str, Any] = field(default_factory=dict)


@dataclass
class SceneConf:
    """Environment geometry used by the foam and collision stages (assumptions)."""

    gravity: list[float] | None = None  # None: the twin's default (docs/models.md)
    foam: dict[str, Any] = field(default_factory=dict)
    rod: dict[str, Any] = field(default_factory=dict)


def schema_of(cls: type, name: str, extra: tuple = (), optional: tuple[str, ...] = ()) -> type:
    """A mutable structured-config dataclass with the fields and defaults of ``cls``.

    The library dataclass stays the one home of each default; the schema only copies it.
    ``extra``: further ``(name, type, field)`` triples; ``optional``: fields whose schema
    default is ``None`` (the library object then picks its own default). Tuples become
    lists (OmegaConf's list nodes).
    """
    hints = get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        typ = hints[f.name]
        default = f.default
        if get_origin(typ) is tuple:
            typ, default = list[get_args(typ)[0]], list(default)
        if f.name in optional:
            out.append((f.name, typ | None, field(default=None)))
        elif isinstance(default, list):
            out.append((f.name, typ, field(default_factory=lambda d=default: list(d))))
        else:
            out.append((f.name, typ, field(default=default)))
    schema = dataclasses.make_dataclass(name, [*out, *extra])
    schema.__module__ = __name__
    return schema


# Where third-party controllers live: modules imported before the schemas are built
# (comma-separated), each defining a madqn.agents.base.Controller subclass with a kind.
CONTROLLER_MODULES_ENV = "MADQN_CONTROLLERS"


@functools.cache  # one class per kind, so that a pickled config finds the same class
def agent_schema(kind: str) -> type:
    """The config schema of one agent kind: ``kind`` and the controller's own
    :meth:`~madqn.agents.base.Controller.hyperparameters` with their defaults (paper
    Table 1 for the DQN family), so a field of another kind is refused by name."""
    from madqn.agents import CONTROLLERS

    if kind not in CONTROLLERS:
        raise ValueError(f"unknown agent kind {kind!r}; valid: {', '.join(sorted(CONTROLLERS))}")
    out = [("kind", str, field(default=kind))]
    for name, (typ, default) in CONTROLLERS[kind].hyperparameters().items():
        if get_origin(typ) is tuple:
            typ, default = list[get_args(typ)[0]], list(default)
        if isinstance(default, list):
            out.append((name, typ, field(default_factory=lambda d=default: list(d))))
        else:
            out.append((name, typ, field(default=default)))
    schema = dataclasses.make_dataclass(schema_name(kind), out)
    schema.__module__ = __name__
    return schema


def schema_name(kind: str) -> str:
    return f"{kind.title().replace('_', '')}AgentConf"


def __getattr__(name: str) -> type:
    """``<Kind>AgentConf`` by name (PEP 562), as pickle looks it up in a launcher's job."""
    for kind in controller_kinds():
        if schema_name(kind) == name:
            return agent_schema(kind)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def controller_kinds() -> list[str]:
    """Every registered controller kind, after importing ``$MADQN_CONTROLLERS``."""
    import importlib
    import os

    from madqn.agents import CONTROLLERS

    for module in filter(None, os.environ.get(CONTROLLER_MODULES_ENV, "").split(",")):
        importlib.import_module(module.strip())
    return sorted(CONTROLLERS)

# The task's readings: the fields and defaults of madqn.task.TaskConfig.
TaskConf = schema_of(TaskConfig, "TaskConf")
DynamicConf = schema_of(DynamicParams, "DynamicConf")

# The shield of Algorithm 2: the fields and defaults of madqn.shield.ShieldConfig.
ShieldConf = schema_of(ShieldConfig, "ShieldConf")


@dataclass
class SourceConf:
    kind: str = "sim"  # sim: compute through the cache | recorded: read data/recorded
    dir: str = "data/recorded"


@dataclass
class CacheConf:
    dir: str = ".cache"
    force: bool = False  # recompute the requested stage even if cached
    viz_every: int = 5  # /tf and /scene every this many steps in the logs (0: none)


@dataclass
class SimTrainConf:
    episodes: int = 100  # the claims are read at 100 episodes (Table 1 allows 150)
    target_mm: list[float] = field(default_factory=lambda: [10.0, -10.0])


HW_TRAIN_INITS = ("scratch", "sim")  # HwTrainConf.init's choices
NITINOL_INITS = ("scratch", "nylon")  # NitinolConf.init's choices


@dataclass
class HwTrainConf:
    episodes: int = 100
    # the text says (10, -10); the Fig. 6 caption says (10, 10)
    target_mm: list[float] = field(default_factory=lambda: [10.0, -10.0])
    init: str = "scratch"  # assumption: scratch | sim (start from the sim-trained weights)
    shield: bool = True  # assumption: Algorithm 1 shields its training loop


@dataclass
class TrajectoryConf:
    shapes: list[str] = field(default_factory=lambda: ["circle", "square", "infinity"])
    # assumption: sizes and periods (the paper gives none); params of madqn.task paths
    paths: dict[str, Any] = field(default_factory=dict)
    lead_in_steps: int = 200


@dataclass
class PayloadConf:
    point_target_mm: list[float] = field(default_factory=lambda: [10.0, 8.0])
    payloads_g: list[float] = field(default_factory=lambda: [0.0, 10.0, 30.0])
    episodes: int = 20  # assumption: repeated point episodes per payload
    trajectory_payload_g: float = 30.0
    shapes: list[str] = field(default_factory=lambda: ["circle", "square"])


@dataclass
class FoamConf:
    points_mm: list[list[float]] = field(
        default_factory=lambda: [[0.0, 8.0], [0.0, 16.0], [10.0, 16.0]])
    repeats: int = 20
    lines: dict[str, Any] = field(default_factory=dict)


@dataclass
class CollisionConf:
    path: dict[str, Any] = field(default_factory=dict)
    duration_s: float = 450.0  # covers both contacts (100 s and 330 s, about 100 s each)
    force_N: float = 2.0
    contacts_s: list[list[float]] = field(default_factory=lambda: [[100.0, 100.0], [330.0, 100.0]])


@dataclass
class NitinolConf:
    robot: dict[str, Any] = field(default_factory=dict)
    payload_g: float = 10.0
    train_episodes: int = 100
    # assumption: a training target inside the small workspace
    target_mm: list[float] = field(default_factory=lambda: [5.0, -5.0])
    init: str = "nylon"  # assumption: nylon (the nylon policy, learning online) | scratch
    shapes: list[str] = field(default_factory=lambda: ["circle", "square"])
    paths: dict[str, Any] = field(default_factory=dict)
    lead_in_steps: int = 200


@dataclass
class ShieldSweepConf:
    """The shield sensitivity grid (the one statement of it; ``make sweep`` reads it)."""

    # every point differs (K * beta <= max(A) = 0.2 mm) but at K = 0.5, where each beta
    # gives the 0.05 mm floor: it lies below the errors met near the path, where K = 1-2
    # shield alike (readings item 15)
    K_mm: list[float] = field(default_factory=lambda: [0.5, 1.0, 1.5, 2.0])
    beta: list[float] = field(default_factory=lambda: [0.05, 0.075, 0.1])
    shape: str = "circle"


@dataclass
class DynamicsConf:
    """The cable step of the dynamics stage (assumption: a 1 mm pitch pull, about 18 deg of
    bend, under the paper's largest payload, long enough for the swing to settle)."""

    q_step_mm: list[float] = field(default_factory=lambda: [1.0, 0.0])
    payload_g: float = 30.0
    duration_s: float = 4.0


@dataclass
class FiguresConf:
    out_dir: str = "figures"


@dataclass
class RobustnessConf:
    """The robustness map (conf/robustness/default.yaml, pipeline/results/robustness_map.py)."""

    point: str | None = None  # one point `<assumption>@<level>` (multirun); None: collect
    include: list[str] = field(default_factory=list)  # assumptions to map; empty: all
    assumptions: dict[str, Any] = field(default_factory=dict)


@dataclass
class ConsistentConf:
    """The history match and its members (conf/consistent/default.yaml, readings item 21)."""

    wave: int | None = None  # a design point's wave (1-based), with index; None: no point
    index: int | None = None
    member: str | None = None  # a member run (conf/member/<id>.yaml sets it)
    points_per_wave: int = 100
    max_waves: int = history_match.MAX_WAVES
    keep_stop: float = history_match.KEEP_STOP
    members: int = 8
    design_seed: int = 0
    method: str = "sobol"
    observations: str = "data/paper/observations.yaml"
    members_out: str = "data/results/members"  # each member's per-seed values (publish)
    member_conf: str = "conf/member"  # each member's override file (publish)
    # every design point's per-seed RMS with its cache key (publish): a fresh clone on the
    # same code reads a point from here instead of computing it again
    points_out: str = "data/results/consistent_points.jsonl"
    # the collecting run leaves a member whose claim stages are neither cached nor
    # committed (members_out, the same stage keys) pending instead of computing it
    members_pending: bool = False
    # "emulated": readings item 22 (pipeline/results/consistent_emulated_run.py), its
    # design points, members e01... and outputs beside item 21's; item 21's sizes above
    # (points_per_wave, max_waves, members) are its sizes too
    reading: str = "item21"
    emulated_points_out: str = "data/results/consistent_emulated_points.jsonl"
    emulated_members_out: str = "data/results/members_emulated"
    # None: readings item 22's stop rule (pipeline.results.implausibility.SHRINK_STOP); 1: no
    # stop by the region's shrinking (tests)
    emulated_shrink_stop: float | None = None
    inputs: dict[str, Any] = field(default_factory=dict)


@dataclass
class Config:
    stage: StageConf = field(default_factory=StageConf)
    robot: RobotConf = field(default_factory=RobotConf)
    plant: PlantConf = field(default_factory=PlantConf)
    effects: EffectsConf = field(default_factory=EffectsConf)
    scene: SceneConf = field(default_factory=SceneConf)
    # agent nodes: each kind's schema comes with its option (conf/agent/<kind>.yaml)
    agent: Any = None
    task: TaskConf = field(default_factory=TaskConf)
    baseline_dqn: Any = None
    baseline_kmoc: Any = None
    shield: ShieldConf = field(default_factory=ShieldConf)
    source: SourceConf = field(default_factory=SourceConf)
    cache: CacheConf = field(default_factory=CacheConf)
    # the replication unit of every verdict (docs/readings.md items 11-12); the paper
    # reports one robot run. 5 seeds: a t-interval with 4 degrees of freedom
    seeds: int = 5
    # seeds per stage, all in one pass where the controller allows
    seed: int = 0  # first seed; a stage runs seeds seed .. seed + seeds - 1
    threads: int = 0  # torch threads per stage process; 0: the cores shared out (runner)
    jobs: int = 2  # stages (and figures) computed side by side (processes); 1: in a row
    stack_slots: int = STACK_SLOTS  # seed slots per stacked pass of a stage's conditions
    sim_train: SimTrainConf = field(default_factory=SimTrainConf)
    hw_train: HwTrainConf = field(default_factory=HwTrainConf)
    trajectory: TrajectoryConf = field(default_factory=TrajectoryConf)
    payload: PayloadConf = field(default_factory=PayloadConf)
    foam: FoamConf = field(default_factory=FoamConf)
    collision: CollisionConf = field(default_factory=CollisionConf)
    nitinol: NitinolConf = field(default_factory=NitinolConf)
    shield_sweep: ShieldSweepConf = field(default_factory=ShieldSweepConf)
    dynamics: DynamicsConf = field(default_factory=DynamicsConf)
    figures: FiguresConf = field(default_factory=FiguresConf)
    robustness: RobustnessConf = field(default_factory=RobustnessConf)
    consistent: ConsistentConf = field(default_factory=ConsistentConf)


def register() -> None:
    """Register the root schema and one schema per group."""
    cs = ConfigStore.instance()
    cs.store(name="schema", node=Config)
    for group, node in [("stage", StageConf), ("robot", RobotConf), ("plant", PlantConf),
                        ("effects", EffectsConf), ("scene", SceneConf),
                        ("shield", ShieldConf), ("source", SourceConf)]:
        cs.store(group=group, name="schema", node=node)
    for kind in controller_kinds():  # conf/agent/<kind>.yaml lists `<kind>_schema` first
        cs.store(group="agent", name=f"{kind}_schema", node=agent_schema(kind))
