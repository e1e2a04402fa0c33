"""The plants of a stage's condition from the config: the twin (with its effects, scene
and calibration), the CC model or a remote robot."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import yaml
from omegaconf import DictConfig, OmegaConf

from madqn.plant import Plant, make_plant

log = logging.getLogger("pipeline")
# the twin's effect parameters (madqn.robot.effects.EffectsConfig)
EFFECT_KEYS = ("delay_steps", "latency_ms", "backlash_mm", "capstan_mu", "noise_mm", "bias_mm",
               "dropout_p")


def plant_source(cfg: DictConfig, model: str | None = None) -> str:
    """What a stage's MCAP names as its data source (madqn.record.SOURCES)."""
    kind, model = cfg.plant.kind, model or cfg.robot.model
    if kind in ("remote", "cc"):
        return kind
    return "mujoco" if kind == "mujoco" and model == "twin" else model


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
    if kind not in ("twin", "mujoco"):
        raise ValueError(f"unknown plant kind {kind!r}; valid names: cc, mujoco, remote, twin")
    kw = dict(params if params is not None else OmegaConf.to_container(cfg.robot.params))
    if model == "twin" and cfg.robot.get("calibration"):  # explicit params win
        kw = {**calibrated_params(cfg), **kw}
    kw.update(twin_effects(cfg) if model == "twin" else {})
    kw["payload_g"] = float(payload_g)
    if model == "twin":
        kw.update({"scene": scene, **scene_kwargs(cfg, scene), **scene_params})
    if kind == "mujoco" and model == "twin":  # the nitinol tube stays quasi-static
        kw.update(OmegaConf.to_container(cfg.plant.dynamic))
        model = "mujoco"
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


def calibrated_params(cfg: DictConfig) -> dict:
    """Twin keywords from ``robot.calibration`` (a calibration.yaml); effect values are
    dropped when ``effects.enabled`` is false."""
    data = yaml.safe_load(Path(cfg.robot.calibration).read_text())
    params = dict(data["params"])
    if not cfg.effects.enabled:
        params = {k: v for k, v in params.items() if k not in EFFECT_KEYS}
    return params
