"""Check every value of the composed config before any stage computes.

The schema (``pipeline/engine/config.py``) refuses misspelt keys and wrong types as Hydra
composes (:mod:`pipeline.engine.checked` says them in one line); a key added with ``+``
passes Hydra, so :func:`validate` first refuses every key no schema field declares (a
free-form dict such as ``robot.params`` is checked by its own rule). It then adds the rules
a type cannot say: finite numbers, ranges, 2-element targets, targets and
paths inside the robot's reach, names of stages, plants and agents. Each rule is a
:mod:`madqn.validate` check called with the full key, so a refusal is one line such as
``hw_train.target_mm: must be finite (got [nan, 0.0])``. :func:`validate` raises the
first :class:`~madqn.validate.InvalidValue`; ``python -m pipeline`` prints it and exits 2.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from typing import Any

from omegaconf import DictConfig, OmegaConf

from madqn import validate as v
from madqn.validate import InvalidValue
from pipeline.engine.config import HW_TRAIN_INITS, NITINOL_INITS, controller_kinds

PLANT_KINDS = ("cc", "twin", "mujoco", "remote")
ROBOT_MODELS = ("twin", "nitinol")
SOURCES = ("sim", "recorded")
AGENT_NODES = ("agent", "baseline_dqn", "baseline_kmoc")
# ConfigStore names that are not options of a group (the schema leaks into the choices)
NOT_OPTIONS = ("schema",)


def validate(cfg: DictConfig, choices: Mapping[str, Any] | None = None,
             stages: Iterable[str] | None = None) -> None:
    """Raise :class:`InvalidValue` for the first value of ``cfg`` that breaks a rule.

    The config sections of data stages are checked for ``stages`` (default: the
    requested stage and its upstream stages, the ones a run may compute); every
    float anywhere must be finite, whatever the stage.

    choices: the defaults-list group choices (``HydraConfig.runtime.choices``), to refuse
    a group option that is a schema rather than a config (``stage=schema``).
    """
    from pipeline.engine.registry import STAGE_NAMES, STAGES

    for group, choice in (choices or {}).items():
        if choice in NOT_OPTIONS:
            raise InvalidValue(group, f"{choice!r} is the schema, not an option of {group}",
                               show_value=False)
    _known_keys(cfg, "")
    c = OmegaConf.to_container(cfg, resolve=True)
    c.pop("hydra", None)
    _finite(c, "")
    v.check_choice("stage.name", c["stage"]["name"], STAGE_NAMES)
    v.check_int("seeds", c["seeds"], 1)
    v.check_int("seed", c["seed"], 0)
    v.check_int("threads", c["threads"], 0)  # 0: the cores shared out (pipeline.engine.runner)
    v.check_int("jobs", c["jobs"], 1)
    v.check_int("stack_slots", c["stack_slots"], 1)
    v.check_int("cache.viz_every", c["cache"]["viz_every"], 0)
    v.check_choice("source.kind", c["source"]["kind"], SOURCES)
    _plant(c)
    _agents(c)
    _shield("shield", c["shield"])
    from madqn.task import TERMINATIONS

    v.check_choice("task.termination", c["task"]["termination"], TERMINATIONS)
    v.check_choice("hw_train.init", c["hw_train"]["init"], HW_TRAIN_INITS)
    v.check_choice("nitinol.init", c["nitinol"]["init"], NITINOL_INITS)
    reach = _robot_reach(c)
    for stage in sorted(stages_of(cfg, c["stage"]["name"]) if stages is None else stages):
        if stage in STAGE_RULES:
            STAGE_RULES[stage](c, reach)
        # a stage driving the robot runs one plant per seed (calibrate drives one)
        if (c["plant"]["kind"] == "remote" and c["seeds"] != 1
                and STAGES[stage].robot in ("nylon", "nitinol")):
            raise InvalidValue("seeds", f"plant=remote drives one physical robot, and stage "
                               f"{stage} runs one per seed: run with seeds=1", c["seeds"])


def schema_keys(cls: type | None) -> list[str]:
    """The field names of a schema dataclass (empty for a free-form dict)."""
    if cls is None or not dataclasses.is_dataclass(cls):
        return []
    return [f.name for f in dataclasses.fields(cls)]


def unknown_key(key: str, keys: list[str]) -> InvalidValue:
    """The refusal of a key the schema does not know, naming the keys it does."""
    where = key.rsplit(".", 1)[0] if "." in key else "the configuration"
    shown = ", ".join(keys[:12]) + (", ..." if len(keys) > 12 else "")
    return InvalidValue(key, f"is not a key of {where} (keys: {shown})", show_value=False)


def _known_keys(node: DictConfig, key: str) -> None:
    """Every key of a schema node is a field of its dataclass (``+shield.Kmm=1`` passes
    Hydra, which adds the key to the structured node); free-form dicts are left to their
    rules, the agent nodes to :func:`_agents` (which names the kind's parameters)."""
    fields = schema_keys(OmegaConf.get_type(node))
    for k, child in node.items_ex(resolve=False):
        full = f"{key}.{k}" if key else str(k)
        if full == "hydra" or (not key and k in AGENT_NODES):
            continue
        if fields and k not in fields:
            raise unknown_key(full, fields)
        if isinstance(child, DictConfig) and not child._is_none():  # None: an unset node
            _known_keys(child, full)


def _finite(node: Any, key: str) -> None:
    """Every float anywhere in the config is finite (NaN and inf are never meaningful)."""
    if isinstance(node, dict):
        for k, val in node.items():
            _finite(val, f"{key}.{k}" if key else str(k))
    elif isinstance(node, list):
        for i, val in enumerate(node):
            _finite(val, f"{key}[{i}]")
    elif isinstance(node, float) and not math.isfinite(node):
        raise InvalidValue(key, "must be finite", node)


def _plant(c: dict) -> None:
    from madqn.plant import plant_defaults
    from madqn.robot.effects import EffectsConfig
    from madqn.robot.notched import NitinolPlant
    from madqn.robot.twin import TwinPlant

    p = c["plant"]
    v.check_choice("plant.kind", p["kind"], PLANT_KINDS)
    v.check_int("plant.port", p["port"], 1, 65535)
    v.check_number("plant.connect_timeout_s", p["connect_timeout_s"], 0.0, lo_open=True)
    v.check_number("plant.read_timeout_s", p["read_timeout_s"], 0.0, lo_open=True)
    v.check_choice("robot.model", c["robot"]["model"], ROBOT_MODELS)
    model = TwinPlant if c["robot"]["model"] == "twin" else NitinolPlant
    v.check_keys("robot.params", c["robot"]["params"], list(plant_defaults(model)))
    v.check_keys("nitinol.robot", c["nitinol"]["robot"], list(plant_defaults(NitinolPlant)))
    effects = c["effects"]["params"]
    v.check_keys("effects.params", effects, list(plant_defaults(TwinPlant)))
    for k, val in effects.items():
        if val is None:  # the twin's default
            continue
        if k in EffectsConfig.__dataclass_fields__:
            try:
                EffectsConfig(**{k: val})
            except (TypeError, ValueError) as exc:
                raise InvalidValue(f"effects.params.{k}", str(exc).split(", got")[0],
                                   val) from None
        elif isinstance(val, int | float) and not isinstance(val, bool):
            v.check_number(f"effects.params.{k}", val, 0.0)
    if p["kind"] == "mujoco":
        _dynamic(p.get("dynamic") or {})
    for k in ("payload_g", "payload_from_s"):
        for where in ("robot.params", "nitinol.robot"):
            node = c["robot"]["params"] if where == "robot.params" else c["nitinol"]["robot"]
            if k in node:
                v.check_number(f"{where}.{k}", node[k], 0.0)


def _dynamic(dynamic: dict) -> None:
    """plant.dynamic: each value as madqn.robot.mujoco_model.DynamicParams checks it."""
    from madqn.robot.mujoco_model import DynamicParams

    for k, val in dynamic.items():
        try:
            DynamicParams(**{k: val})
        except (TypeError, ValueError) as exc:
            raise InvalidValue(f"plant.dynamic.{k}", str(exc).split(", got")[0], val) from None


# an agent field's range, checked wherever a kind has the field: (low, high, low open)
NUMBER_RULES = {"lr": (0.0, None, True), "gamma": (0.0, 1.0, False),
                "eps_start": (0.0, 1.0, False), "eps_min": (0.0, 1.0, False),
                "eps_decay": (0.0, 1.0, True), "gain": (0.0, 1.0, True),
                "lambda_": (0.0, None, False), "z_weight": (0.0, None, False)}
INT_RULES = {"batch_size": 1, "buffer_size": "batch", "target_update_steps": 1,
             "learning_starts": 0}


def _agents(c: dict) -> None:
    """Each agent node: a registered kind, exactly that kind's fields, and each known
    field's range wherever the kind has it (the library checks the rest when it builds)."""
    from madqn.agents import CONTROLLERS

    for name in AGENT_NODES:
        a = c[name]
        kind = v.check_choice(f"{name}.kind", a.get("kind"), controller_kinds())
        valid = CONTROLLERS[kind].hyperparameters()
        unknown = sorted(set(a) - {"kind"} - set(valid))
        if unknown:
            raise InvalidValue(f"{name}.{unknown[0]}", f"is not a parameter of agent kind "
                               f"{kind!r} (valid: {', '.join(valid)})", a[unknown[0]])
        if "hidden" in a:
            for i, width in enumerate(a["hidden"] or ()):
                v.check_int(f"{name}.hidden[{i}]", width, 1)
        if a.get("actions") is not None:
            from madqn.task import SINGLE_ACTION_SETS

            v.check_choice(f"{name}.actions", a["actions"], SINGLE_ACTION_SETS)
        for key, (lo, hi, lo_open) in NUMBER_RULES.items():
            if a.get(key) is not None:
                v.check_number(f"{name}.{key}", a[key], lo, hi, lo_open=lo_open)
        for key, lo in INT_RULES.items():
            if a.get(key) is not None:
                v.check_int(f"{name}.{key}", a[key], a["batch_size"] if lo == "batch" else lo)
        if a.get("loss") is not None:
            v.check_choice(f"{name}.loss", a["loss"], ("mse", "huber"))
        if a.get("model") is not None:
            from madqn.agents.kmoc import MODELS

            v.check_choice(f"{name}.model", a["model"], MODELS)


def _shield(key: str, s: dict) -> None:
    from madqn.shield import DISTANCES, SAFE_SETS

    v.check_number(f"{key}.K_mm", s["K_mm"], 0.0)
    v.check_number(f"{key}.beta", s["beta"], 0.0, 1.0, lo_open=True)
    v.check_number(f"{key}.min_boundary_mm", s["min_boundary_mm"], 0.0, lo_open=True)
    v.check_choice(f"{key}.distance", s["distance"], DISTANCES)
    v.check_choice(f"{key}.safe_set", s["safe_set"], SAFE_SETS)


def _robot_reach(c: dict) -> float:
    """Reach of the robot the hardware stages drive (the ideal CC model for plant=cc)."""
    if c["plant"]["kind"] == "cc":
        return v.model_reach_mm("cc")
    return v.model_reach_mm(c["robot"]["model"], c["robot"]["params"])


def _path(key: str, spec: Any, reach: float, **override) -> None:
    from madqn.task import TRAJECTORIES, make_trajectory

    if not isinstance(spec, dict) or "name" not in spec:
        raise InvalidValue(key, "must be a path: {name: circle|square|infinity|line|point, "
                                "...its parameters}", spec)
    params = {**spec, **override}
    name = v.check_choice(f"{key}.name", params.pop("name"), TRAJECTORIES)
    for k in ("center_mm", "start_mm", "end_mm", "target_mm"):
        if k in params:
            v.check_point_mm(f"{key}.{k}", params[k])
    for k in ("radius_mm", "side_mm", "width_mm", "height_mm"):
        if k in params:
            v.check_number(f"{key}.{k}", params[k], 0.0)
    for k in ("period_s", "duration_s", "loops"):
        if k in params:
            v.check_number(f"{key}.{k}", params[k], 0.0, lo_open=True)
    try:
        path = make_trajectory(name, **params)
    except (TypeError, ValueError) as exc:
        raise InvalidValue(key, str(exc), show_value=False) from None
    v.check_path_mm(key, path, reach)


def _shape_paths(key: str, shapes: list, paths: dict, paths_key: str, reach: float) -> None:
    """Each shape named in ``shapes`` has a path in ``paths`` that the robot can reach."""
    for i, shape in enumerate(shapes):
        if shape not in paths:
            raise InvalidValue(f"{key}[{i}]" if key.endswith("s") else key,
                               f"has no path in {paths_key}; defined: " + ", ".join(paths),
                               shape)
        _path(f"{paths_key}.{shape}", paths[shape], reach)


def _sim_train(c: dict, reach: float) -> None:
    s = c["sim_train"]
    v.check_int("sim_train.episodes", s["episodes"], 1)
    v.check_target_mm("sim_train.target_mm", s["target_mm"], v.model_reach_mm("cc"))


def _hw_train(c: dict, reach: float) -> None:
    h = c["hw_train"]
    v.check_int("hw_train.episodes", h["episodes"], 1)
    v.check_target_mm("hw_train.target_mm", h["target_mm"], reach)


def _trajectory(c: dict, reach: float) -> None:
    t = c["trajectory"]
    v.check_int("trajectory.lead_in_steps", t["lead_in_steps"], 0)
    _shape_paths("trajectory.shapes", t["shapes"], t["paths"], "trajectory.paths", reach)


def _payload(c: dict, reach: float) -> None:
    p = c["payload"]
    v.check_target_mm("payload.point_target_mm", p["point_target_mm"], reach)
    for i, grams in enumerate(p["payloads_g"]):
        v.check_number(f"payload.payloads_g[{i}]", grams, 0.0)
    v.check_int("payload.episodes", p["episodes"], 1)
    v.check_number("payload.trajectory_payload_g", p["trajectory_payload_g"], 0.0)
    _shape_paths("payload.shapes", p["shapes"], c["trajectory"]["paths"], "trajectory.paths",
                 reach)


def _foam(c: dict, reach: float) -> None:
    f = c["foam"]
    for i, point in enumerate(f["points_mm"]):
        v.check_target_mm(f"foam.points_mm[{i}]", point, reach)
    v.check_int("foam.repeats", f["repeats"], 1)
    for name, spec in f["lines"].items():
        _path(f"foam.lines.{name}", spec, reach)


def _collision(c: dict, reach: float) -> None:
    col = c["collision"]
    duration = v.check_number("collision.duration_s", col["duration_s"], 0.0, lo_open=True)
    v.check_number("collision.force_N", col["force_N"], 0.0)
    period = v.check_number("collision.path.period_s", col["path"].get("period_s"), 0.0,
                            lo_open=True)
    _path("collision.path", col["path"], reach, loops=duration / period)
    for i, window in enumerate(col["contacts_s"]):
        if len(window) != 2:
            raise InvalidValue(f"collision.contacts_s[{i}]", "must be [start_s, duration_s]",
                               window)
        v.check_number(f"collision.contacts_s[{i}][0]", window[0], 0.0)
        v.check_number(f"collision.contacts_s[{i}][1]", window[1], 0.0, lo_open=True)


def _nitinol(c: dict, reach: float) -> None:
    n = c["nitinol"]
    small = v.model_reach_mm("nitinol", n["robot"])
    v.check_number("nitinol.payload_g", n["payload_g"], 0.0)
    v.check_int("nitinol.train_episodes", n["train_episodes"], 1)
    v.check_target_mm("nitinol.target_mm", n["target_mm"], small)
    v.check_int("nitinol.lead_in_steps", n["lead_in_steps"], 0)
    _shape_paths("nitinol.shapes", n["shapes"], n["paths"], "nitinol.paths", small)


def _shield_sweep(c: dict, reach: float) -> None:
    sw = c["shield_sweep"]
    for i, K in enumerate(sw["K_mm"]):
        v.check_number(f"shield_sweep.K_mm[{i}]", K, 0.0)
    for i, beta in enumerate(sw["beta"]):
        v.check_number(f"shield_sweep.beta[{i}]", beta, 0.0, 1.0, lo_open=True)
    _shape_paths("shield_sweep.shape", [sw["shape"]], c["trajectory"]["paths"],
                 "trajectory.paths", reach)


# the rules of each data stage's own config section
STAGE_RULES = {"sim_train": _sim_train, "hw_train": _hw_train, "trajectory": _trajectory,
               "payload": _payload, "foam": _foam, "collision": _collision,
               "nitinol": _nitinol, "shield_sweep": _shield_sweep}


def stages_of(cfg: DictConfig, name: str) -> set[str]:
    """``name`` and every stage upstream of it (the stages a run may compute)."""
    from pipeline.engine.runner import stage_module

    seen: set[str] = set()
    todo = [name]
    while todo:
        stage = todo.pop()
        if stage not in seen:
            seen.add(stage)
            todo.extend(stage_module(stage).upstream(cfg))
    return seen
