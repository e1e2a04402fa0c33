"""One Plant interface for every robot: CC simulator, hardware twin, nitinol tube, remote.

A plant is driven by cable increments ``dq_mm = (dq_pitch, dq_yaw)`` once per control
period ``dt_s`` and answers with an :class:`Observation`. The guard in
:meth:`Plant.step` runs before any model: a non-finite command is refused (the state
does not move), and a command beyond the robot's cable limit ``q_limit_mm`` is clamped.
Both are reported in the Observation. Each model sets its own limit: the CC segment a
disk of the pull of a ``max_bend_deg`` bend; the twin and the nitinol tube each motor's
cable travel (a box; their joint stops bound the bend inside the model).
"""

from __future__ import annotations

import importlib
import inspect
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from madqn.kernels import libm

DT_S = 0.05  # 20 Hz control rate (paper, Fig. 7 caption)
# cable offset from the axis of the 8 mm robot (assumption, DESIGN 3.1): the guard's
# default radius and the CC model's (madqn.robot.cc.R_MM)
NOMINAL_R_MM = 3.25


@dataclass(frozen=True)
class Observation:
    """What a plant reports after a reset or a step.

    tip_mm: (3,) measured tip position (tracker output, with its noise), mm.
    q_mm: (2,) cable pulls (pitch, yaw) now in force after the guard, mm.
    t_s: time since the last reset, s.
    contact_N: magnitude of the external contact force (foam and rod), N.
    true_tip_mm: (3,) noise-free model tip (equals ``tip_mm`` on a real robot), mm.
    clamped: the last command was clamped to the bend limit.
    refused: the last command was refused (non-finite) and did not move the robot.
    backbone_mm: (n, 3) backbone points base to tip for visualisation, or None.
    payload_g: payload hanging at the tip at this time, g.
    """

    tip_mm: np.ndarray
    q_mm: np.ndarray
    t_s: float
    contact_N: float = 0.0
    true_tip_mm: np.ndarray | None = None
    clamped: bool = False
    refused: bool = False
    backbone_mm: np.ndarray | None = None
    payload_g: float = 0.0


@dataclass
class PlantState:
    """Solver output for one commanded cable pull."""

    true_tip_mm: np.ndarray
    measured_tip_mm: np.ndarray
    contact_N: float = 0.0
    backbone_mm: np.ndarray | None = None
    payload_g: float = 0.0
    extra: dict = field(default_factory=dict)


class Plant(ABC):
    """Base class: command guard, clock and bookkeeping; subclasses supply the model.

    Subclasses implement :meth:`_reset_model` and :meth:`_solve`; they never see a
    command that the guard refused or had to clamp to ``q_limit_mm``.
    """

    name: str = "plant"

    def __init__(self, dt_s: float = DT_S, r_mm: float = NOMINAL_R_MM, max_bend_deg: float = 90.0,
                 q_limit_mm: float | None = None, per_motor: bool = False):
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be positive, got {dt_s!r}")
        self.dt_s = float(dt_s)
        self.r_mm = float(r_mm)
        if q_limit_mm is None:  # the pull of a max_bend_deg bend on the nominal CC map
            q_limit_mm = self.r_mm * np.deg2rad(float(max_bend_deg))
        if not (np.isfinite(q_limit_mm) and q_limit_mm > 0):
            raise ValueError(f"the cable limit must be positive, got {q_limit_mm!r} mm")
        self.q_limit_mm = float(q_limit_mm)
        # per_motor: each motor pair has its own travel (a box in cable space); otherwise
        # the limit is on the bend, a disk (the CC model's 90 degrees)
        self.per_motor = bool(per_motor)
        # the bend the limit allows on the CC map (what the hardware link reports)
        self.max_bend_deg = float(np.rad2deg(self.q_limit_mm / self.r_mm))
        self.q_mm = np.zeros(2)
        self.t_s = 0.0
        self.rng = np.random.default_rng()
        self._last: Observation | None = None

    # -- the interface ----------------------------------------------------------------
    def reset(self, seed: int | None = None) -> Observation:
        """Straighten the robot, restart the clock and (if given) reseed the noise."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.q_mm = np.zeros(2)
        self.t_s = 0.0
        self._reset_model(self.rng)
        return self._observe(self._solve(self.q_mm.copy()))

    def home(self) -> Observation:
        """Return to straight (q = 0) between episodes; the clock and noise go on."""
        self.q_mm = np.zeros(2)
        self.t_s += self.dt_s
        return self._observe(self._solve(self.q_mm.copy()))

    def step(self, dq_mm) -> Observation:
        """Apply cable increments ``dq_mm`` (2,) in mm for one control period."""
        dq = np.asarray(dq_mm, dtype=float)
        if dq.shape != (2,):
            raise ValueError(f"dq_mm must have shape (2,), got {dq.shape}")
        self.t_s += self.dt_s
        if not np.all(np.isfinite(dq)):
            if self._last is None:
                raise RuntimeError("step() before reset()")
            return self._observe(self._solve(self.q_mm.copy()), refused=True)
        q_new, clamped = self.clamp(self.q_mm + dq)
        self.q_mm = q_new
        return self._observe(self._solve(q_new.copy()), clamped=clamped)

    def clamp(self, q_mm: np.ndarray) -> tuple[np.ndarray, bool]:
        """Project cable pulls onto the limit: the box ``|q_i| <= q_limit_mm`` of each
        motor's travel if ``per_motor``, else radially onto the disk ``|q| <= q_limit_mm``."""
        if self.per_motor:
            q = np.clip(np.asarray(q_mm, dtype=float), -self.q_limit_mm, self.q_limit_mm)
            return q, bool(np.any(q != q_mm))
        norm = float(libm.hypot(q_mm[0], q_mm[1]))
        if norm <= self.q_limit_mm:
            return np.asarray(q_mm, dtype=float), False
        return np.asarray(q_mm, dtype=float) * (self.q_limit_mm / norm), True

    def close(self) -> None:  # noqa: B027 - optional hook, a no-op for simulated plants
        """Release resources (sockets, files); a no-op for simulated plants."""

    def hold(self) -> None:  # noqa: B027 - optional hook, a no-op for simulated plants
        """The controller stops controlling for a while: hold the pose, nothing unattended.

        A real robot is told to stop (its watchdog disarmed until the next ``step`` or
        ``home``); a simulated plant holds its pose between steps anyway. Changes no state
        a later step depends on.
        """

    @property
    def last(self) -> Observation:
        if self._last is None:
            raise RuntimeError("no observation yet: call reset() first")
        return self._last

    # -- what a model provides ----------------------------------------------------------
    @abstractmethod
    def _reset_model(self, rng: np.random.Generator) -> None:
        """Reset internal model state (warm starts, hysteresis, delays)."""

    @abstractmethod
    def _solve(self, q_mm: np.ndarray) -> PlantState:
        """Model response to cable pulls ``q_mm`` (2,) held for one period."""

    def _observe(self, st: PlantState, clamped: bool = False, refused: bool = False):
        obs = Observation(
            tip_mm=np.asarray(st.measured_tip_mm, dtype=float),
            q_mm=self.q_mm.copy(),
            t_s=self.t_s,
            contact_N=float(st.contact_N),
            true_tip_mm=np.asarray(st.true_tip_mm, dtype=float),
            clamped=clamped,
            refused=refused,
            backbone_mm=st.backbone_mm,
            payload_g=float(st.payload_g),
        )
        self._last = obs
        return obs


# name -> "module:Class", imported lazily so that `madqn` stays light to import
PLANTS: dict[str, str] = {
    "cc": "madqn.robot.cc:CCPlant",
    "twin": "madqn.robot.twin:TwinPlant",
    "nitinol": "madqn.robot.notched:NitinolPlant",
    "mujoco": "madqn.robot.mujoco_plant:MujocoPlant",
    "remote": "madqn.hardware.client:RemotePlant",
}


def plant_class(name: str) -> type[Plant]:
    """The Plant subclass registered as ``name`` in :data:`PLANTS`."""
    if name not in PLANTS:
        raise ValueError(f"unknown plant {name!r}; valid names: {', '.join(sorted(PLANTS))}")
    module, cls = PLANTS[name].split(":")
    return getattr(importlib.import_module(module), cls)


def plant_defaults(cls: type[Plant]) -> dict[str, Any]:
    """The flat keyword names :func:`construct` accepts for ``cls``, with their defaults."""
    if hasattr(cls, "parameter_defaults"):
        return dict(cls.parameter_defaults())
    return {k: p.default for k, p in inspect.signature(cls).parameters.items()}


def plant_parameters(cls: type[Plant]) -> set[str]:
    """The flat keyword names :func:`construct` accepts for ``cls``."""
    return set(plant_defaults(cls))


def construct(cls: type[Plant], **params) -> Plant:
    """Build ``cls`` from flat keyword names; a class that groups its parameters in
    dataclasses routes them with a ``from_params`` classmethod (the twin does)."""
    return getattr(cls, "from_params", cls)(**params)


def make_plant(name: str, **params) -> Plant:
    """Build a plant by name (``"cc"``, ``"twin"``, ``"nitinol"``, ``"mujoco"``,
    ``"remote"``) from flat keyword names, e.g.
    ``make_plant("twin", payload_g=10.0, rod_d_mm=0.9)``."""
    return construct(plant_class(name), **params)
