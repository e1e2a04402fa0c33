"""The robot driver the server talks to: the :class:`Robot` interface a lab implements over
its motors and tracker, and :class:`PlantRobot`, which serves a simulated
:class:`madqn.plant.Plant` through it.
"""

from __future__ import annotations

import dataclasses
import hashlib
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
import orjson
import yaml

from madqn.hardware.protocol import SCENE_NAMES, MessageError
from madqn.plant import PLANTS, Plant, construct, plant_class, plant_defaults, plant_parameters
from madqn.task import ACTIONS_MM

# the largest increment per axis per step a served plant accepts: the task's largest action
MAX_STEP_MM = float(np.max(np.abs(ACTIONS_MM)))
# plants the server can serve: every registered plant but the client of a server
SERVABLE = tuple(sorted(name for name in PLANTS if name != "remote"))


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _is_vec3(v: Any) -> bool:
    return isinstance(v, list) and len(v) == 3 and all(map(_is_number, v))


def _is_pairs(v: Any) -> bool:
    return isinstance(v, list) and all(
        isinstance(p, list) and len(p) == 2 and all(map(_is_number, p)) for p in v)


# scene keyword arguments a scene request may set (where the plant's constructor takes
# them): name -> (check of the JSON value, what it must be)
SCENE_PARAMS: dict[str, tuple[Any, str]] = {
    "payload_from_s": (_is_number, "a number (s)"),
    "gravity": (_is_vec3, "[x, y, z] numbers"),
    "rod_force_N": (_is_number, "a number (N)"),
    "rod_contacts_s": (_is_pairs, "a list of [start_s, duration_s] numbers"),
    "rod_dirs": (lambda v: isinstance(v, list) and v and all(map(_is_vec3, v)),
                 "a non-empty list of [x, y, z] numbers"),
    "rod_ramp_s": (_is_number, "a number (s)"),
    "rod_mode": (lambda v: isinstance(v, str), 'a string, "position" or "force"'),
    "rod_k_N_per_mm": (_is_number, "a number (N/mm)"),
    "foam": (lambda v: isinstance(v, dict), "an object of Foam fields"),
}


@dataclass
class Reading:
    """One sample of the robot's sensors.

    t_s: robot clock, s since the last reset. tip_mm: (3,) tracked tip position, mm.
    q_mm: (2,) cable pulls (pitch, yaw), mm. motors_mm: (4,) motor positions 1..4, mm of
    cable. contact_N / payload_g: known external force (N) and tip payload (g), or None.
    backbone_mm: (n, 3) backbone points base to tip, or None. clamped: the last move was
    clamped to the bend limit by the robot.
    """

    t_s: float
    tip_mm: np.ndarray
    q_mm: np.ndarray
    motors_mm: np.ndarray
    contact_N: float | None = None
    payload_g: float | None = None
    backbone_mm: np.ndarray | None = None
    clamped: bool = False


def motors_mm_from_q(q_mm: np.ndarray) -> np.ndarray:
    """Motor positions (4,) for pulls (q_p, q_y): motor 2 pulls q_p, 4 releases it; 1/3 yaw."""
    return np.array([q_mm[1], q_mm[0], -q_mm[1], -q_mm[0]], dtype=float)


def beyond_limit(q_mm: np.ndarray, q_limit_mm: float, per_motor: bool = False) -> bool:
    """Whether cable pulls (2,) leave the allowed region: the box ``|q_i| <= q_limit_mm``
    of each motor's travel (``per_motor``) or the disk ``|q| <= q_limit_mm``."""
    size = float(np.max(np.abs(q_mm))) if per_motor else float(np.hypot(q_mm[0], q_mm[1]))
    return size > q_limit_mm


def clamp_to_disk(q_mm: np.ndarray, q_limit_mm: float, per_motor: bool = False
                  ) -> tuple[np.ndarray, bool]:
    """Project cable pulls (2,) onto the allowed region: clip each motor to its travel
    (``per_motor``) or project radially onto the disk of radius ``q_limit_mm``."""
    if per_motor:
        q = np.clip(np.asarray(q_mm, dtype=float), -q_limit_mm, q_limit_mm)
        return q, bool(np.any(q != np.asarray(q_mm, dtype=float)))
    norm = float(np.hypot(q_mm[0], q_mm[1]))
    if norm <= q_limit_mm:
        return np.asarray(q_mm, dtype=float), False
    return np.asarray(q_mm, dtype=float) * (q_limit_mm / norm), True


class Robot(ABC):
    """What a lab implements for its hardware: motors plus tip tracker.

    The server calls these one at a time (under one lock) but not always from the same
    thread (each connection has its own; a guard's ``stop`` comes on its own); it has
    checked every increment against ``max_step_mm`` and, unless the client asked for
    clamping, the cable limit (:meth:`move`). Methods block until the motion is done and
    the sample is taken.
    """

    name: str = "robot"
    serial: str | None = None  # the lab's serial number or asset tag of this robot
    length_mm: float | None = None  # the continuum segment's length, mm
    calibration_sha256: str | None = None  # hash of the calibration the driver uses

    def identity(self) -> dict[str, Any]:
        """What tells this robot from any other, sent in the ``hello`` reply: ``name``,
        ``serial``, ``length_mm`` and ``calibration_sha256`` (e.g. of the file of motor
        offsets and tracker registration the driver loads; :func:`file_sha256`). A client
        keys its cached results by it: change any of them and nothing measured on
        another robot is reused."""
        return {"name": self.name, "serial": self.serial, "length_mm": self.length_mm,
                "calibration_sha256": self.calibration_sha256}

    @abstractmethod
    def limits(self) -> dict[str, float]:
        """``q_limit_mm`` (cable limit), ``max_step_mm``, ``r_mm``, ``dt_s``; optional
        ``per_motor`` (true: the limit is each motor's travel, a box; false or absent: a
        disk of that radius) and ``max_bend_deg``."""

    @abstractmethod
    def home(self, reset: bool, seed: int | None) -> Reading:
        """Drive to straight (q = 0); ``reset`` also restarts the clock (and reseeds a model)."""

    @abstractmethod
    def move(self, dq_mm: np.ndarray) -> Reading:
        """Apply cable increments (2,) mm for one control period, then sample the sensors.

        ``|dq_mm[i]| <= max_step_mm`` is guaranteed. If ``q + dq_mm`` leaves the cable
        limit (the client asked for clamping), project it onto the limit
        (:func:`clamp_to_disk`) and report ``clamped``.
        """

    @abstractmethod
    def read(self) -> Reading:
        """Sample the sensors without moving."""

    @abstractmethod
    def stop(self) -> None:
        """Halt the motors and hold position (watchdog, disconnect, ``stop`` request)."""

    def check_scene(self, payload_g: float, scene: str, params: dict[str, Any]) -> None:
        """Refuse a scene request before the motors are stopped (optional; no-op default).

        Raise ``MessageError("unsupported" | "bad_request", ...)`` for a request that
        :meth:`configure` would refuse anyway, so that a refusal stops nothing. A robot
        that keeps the default :meth:`configure` answers ``unsupported`` here already.
        """
        if type(self).configure is Robot.configure:
            self.configure(payload_g, scene, params)

    def configure(self, payload_g: float, scene: str, params: dict[str, Any]) -> None:
        """Set up ``payload_g`` (g at the tip), ``scene`` and its ``params`` for the next run.

        Called on a ``scene`` request after :meth:`check_scene`, with the motors stopped;
        it must be in force from the next :meth:`home` with ``reset``. Raise
        ``MessageError("unsupported", ...)`` if the robot cannot (this default),
        ``MessageError("bad_request", ...)`` for values it refuses. A lab robot may
        implement it by prompting the operator to hang the weight or place the foam and
        returning once they confirm.
        """
        raise MessageError("unsupported", f"robot {self.name!r} cannot change its payload or "
                           "scene; set it up by hand and run with the default scene")


class PlantRobot(Robot):
    """A :class:`madqn.plant.Plant` served as a robot (twin, nitinol or cc).

    ``plant_params``: the keyword arguments ``plant`` was built with (None: its defaults).
    :meth:`configure` builds ``type(plant)(**plant_params, **scene kwargs)``, so the
    server's own plant parameters stay, and swaps it in at the next home with reset.
    """

    def __init__(self, plant: Plant, max_step_mm: float = MAX_STEP_MM,
                 plant_params: dict[str, Any] | None = None, serial: str | None = None):
        self.plant = plant
        self.name = plant.name
        self.serial = serial
        self.max_step_mm = float(max_step_mm)
        self.plant_params = dict(plant_params or {})
        # a simulated robot's calibration is its parameters: the defaults and the --set ones
        params = {**plant_defaults(type(plant)), **self.plant_params}
        length = getattr(plant, "length_mm", params.get("length_mm"))
        self.length_mm = None if length is None else float(length)
        self.calibration_sha256 = hashlib.sha256(orjson.dumps(
            params, default=repr, option=orjson.OPT_SORT_KEYS)).hexdigest()
        self._pending: Plant | None = None  # configured, in force from the next reset
        # one solve now, so that compilation and caches are warm before the first client
        plant.reset()

    def limits(self) -> dict[str, float]:
        return {"q_limit_mm": self.plant.q_limit_mm, "max_step_mm": self.max_step_mm,
                "r_mm": self.plant.r_mm, "dt_s": self.plant.dt_s,
                "max_bend_deg": self.plant.max_bend_deg, "per_motor": self.plant.per_motor}

    def home(self, reset: bool, seed: int | None) -> Reading:
        if reset and self._pending is not None:
            self.plant, self._pending = self._pending, None
        return self._reading(self.plant.reset(seed) if reset else self.plant.home())

    def move(self, dq_mm: np.ndarray) -> Reading:
        return self._reading(self.plant.step(dq_mm))

    def read(self) -> Reading:
        return self._reading(self.plant.last)

    def stop(self) -> None:
        # a simulated plant holds its pose between steps: there is no motion to halt
        return None

    def check_scene(self, payload_g: float, scene: str, params: dict[str, Any]) -> None:
        """Build the plant for this scene and drop it: every refusal comes before a stop."""
        self._build(payload_g, scene, params)

    def configure(self, payload_g: float, scene: str, params: dict[str, Any]) -> None:
        """Build the plant for this scene and keep it until the next home with reset."""
        self._pending = self._build(payload_g, scene, params)

    def _build(self, payload_g: float, scene: str, params: dict[str, Any]) -> Plant:
        """``type(plant)(**plant_params, **scene kwargs)``; :class:`MessageError` naming the
        field for a value it refuses. ``params["foam"]`` is a dict of
        :class:`madqn.robot.scene.Foam` fields."""
        cls = type(self.plant)
        takes = plant_parameters(cls)
        scenes = SCENE_NAMES if "scene" in takes else ("free",)
        if scene not in scenes or (payload_g != 0 and "payload_g" not in takes):
            what = ", ".join(scenes) + ("" if "payload_g" in takes else " and no payload")
            raise MessageError("unsupported", f"the served {self.name} models scene(s) {what}; "
                               f"it cannot set scene {scene!r} with {payload_g:g} g")
        valid = [k for k in SCENE_PARAMS if k in takes]
        unknown = sorted(set(params) - set(valid))
        if unknown:
            raise MessageError("bad_request", f"unknown scene parameter(s) {', '.join(unknown)} "
                               f"for the served {self.name}; valid: {', '.join(valid) or 'none'}")
        for key, value in params.items():
            check, must = SCENE_PARAMS[key]
            if not check(value):
                raise MessageError("bad_request", f'scene parameter "{key}" must be {must}, '
                                   f"got {value!r}")
        kw = {**self.plant_params, **params}
        if "payload_g" in takes:
            kw["payload_g"] = payload_g
        if "scene" in takes:
            kw["scene"] = scene
        if kw.get("foam") is not None:
            kw["foam"] = as_foam(kw["foam"])
        try:
            return construct(cls, **kw)
        except (TypeError, ValueError) as exc:
            raise MessageError("bad_request", f"invalid scene for the served {self.name}: "
                               f"{exc}") from None

    @staticmethod
    def _reading(obs) -> Reading:
        return Reading(t_s=obs.t_s, tip_mm=obs.tip_mm, q_mm=obs.q_mm,
                       motors_mm=motors_mm_from_q(obs.q_mm), contact_N=obs.contact_N,
                       payload_g=obs.payload_g, backbone_mm=obs.backbone_mm,
                       clamped=obs.clamped)


def as_foam(spec: Any):
    """A :class:`madqn.robot.scene.Foam` from a dict of its fields (lists become tuples)."""
    from madqn.robot.scene import Foam

    if isinstance(spec, Foam):
        return spec
    names = [f.name for f in dataclasses.fields(Foam)]
    if not isinstance(spec, dict) or set(spec) - set(names):
        raise MessageError("bad_request", f"foam must be an object with fields from "
                           f"{', '.join(names)}; got {spec!r}")
    return Foam(**{k: tuple(v) if isinstance(v, list) else v for k, v in spec.items()})


def file_sha256(path) -> str:
    """SHA-256 (hex) of a file's bytes: a robot's ``calibration_sha256`` from its
    calibration file."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def reading_message(r: Reading, seq: int) -> dict:
    """The ``read`` reply for one :class:`Reading` with sequence number ``seq``."""
    def opt(v: float | None) -> float | None:
        return None if v is None else float(v)

    return {"type": "read", "seq": seq, "t_s": float(r.t_s), "tip_mm": r.tip_mm,
            "q_mm": r.q_mm, "motors_mm": r.motors_mm, "contact_N": opt(r.contact_N),
            "payload_g": opt(r.payload_g), "backbone_mm": r.backbone_mm,
            "clamped": bool(r.clamped)}


# -- serving a simulated plant from the command line ---------------------------------------
def parse_params(items: list[str]) -> dict[str, Any]:
    """``["rod_d_mm=0.9", "gravity=[0,1,0]", ...]`` -> a dict; each value is read as JSON,
    else as YAML (``{a: 1}``, ``yes``), else kept as the string. ValueError if not NAME=VALUE."""
    params: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.isidentifier():
            raise ValueError(f"plant parameter {item!r} is not NAME=VALUE")
        try:
            params[key] = orjson.loads(value)
        except orjson.JSONDecodeError:
            try:
                params[key] = yaml.safe_load(value)
            except yaml.YAMLError:
                params[key] = value
    return params


def serve_plant(name: str, params: dict[str, Any], max_step_mm: float = MAX_STEP_MM,
                serial: str | None = None) -> PlantRobot:
    """A :class:`PlantRobot` over ``make_plant(name, **params)``; one-line ValueError for an
    unknown plant or parameter name (listing the valid ones) or a value it refuses."""
    if name not in SERVABLE:
        raise ValueError(f"cannot serve plant {name!r}; valid names: {', '.join(SERVABLE)}")
    cls = plant_class(name)
    defaults = plant_defaults(cls)
    unknown = sorted(set(params) - set(defaults))
    if unknown:
        raise ValueError(f"unknown {name} parameter(s) {', '.join(unknown)}; valid: "
                         f"{', '.join(defaults)}")
    for key, value in params.items():
        default = defaults[key]
        if _is_number(default) and not _is_number(value):
            raise ValueError(f"{name} parameter {key} must be a number, got {value!r}")
    kw = dict(params)
    try:
        if kw.get("foam") is not None:  # a JSON object of Foam fields on the command line
            kw["foam"] = as_foam(kw["foam"])
        return PlantRobot(construct(cls, **kw), max_step_mm, params, serial)
    except (TypeError, ValueError, MessageError) as exc:
        raise ValueError(f"cannot build the {name} with {params}: {exc}") from None
