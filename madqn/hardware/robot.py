"""What the server drives: the :class:`Robot` interface a lab implements for its hardware,
and :class:`PlantRobot`, which serves a simulated :class:`madqn.plant.Plant`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from madqn.plant import Plant

MAX_STEP_MM = 0.2  # largest action of the task (ACTIONS_MM), per axis per step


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


def clamp_to_disk(q_mm: np.ndarray, q_limit_mm: float) -> tuple[np.ndarray, bool]:
    """Project cable pulls (2,) radially onto the disk of radius ``q_limit_mm``."""
    norm = float(np.hypot(q_mm[0], q_mm[1]))
    if norm <= q_limit_mm:
        return np.asarray(q_mm, dtype=float), False
    return np.asarray(q_mm, dtype=float) * (q_limit_mm / norm), True


class Robot(ABC):
    """What a lab implements for its hardware: motors plus tip tracker.

    The server calls these from one thread at a time and has already checked every
    command against :meth:`limits`; methods block until the motion is done and the
    sample is taken.
    """

    name: str = "robot"

    @abstractmethod
    def limits(self) -> dict[str, float]:
        """``q_limit_mm`` (cable disk radius), ``max_step_mm``, ``r_mm``, ``dt_s``."""

    @abstractmethod
    def home(self, reset: bool, seed: int | None) -> Reading:
        """Drive to straight (q = 0); ``reset`` also restarts the clock (and reseeds a model)."""

    @abstractmethod
    def move(self, dq_mm: np.ndarray) -> Reading:
        """Apply cable increments (2,) mm for one control period, then sample the sensors.

        ``|dq_mm[i]| <= max_step_mm`` is guaranteed. If ``q + dq_mm`` leaves the cable disk
        (the client asked for clamping), project it radially onto the disk
        (:func:`clamp_to_disk`) and report ``clamped``.
        """

    @abstractmethod
    def read(self) -> Reading:
        """Sample the sensors without moving."""

    @abstractmethod
    def stop(self) -> None:
        """Halt the motors and hold position (watchdog, disconnect, ``stop`` request)."""


class PlantRobot(Robot):
    """A :class:`madqn.plant.Plant` served as a robot (twin, nitinol or cc)."""

    def __init__(self, plant: Plant, max_step_mm: float = MAX_STEP_MM):
        self.plant = plant
        self.name = plant.name
        self.max_step_mm = float(max_step_mm)
        # one solve now, so that compilation and caches are warm before the first client
        plant.reset()

    def limits(self) -> dict[str, float]:
        return {"q_limit_mm": self.plant.q_limit_mm, "max_step_mm": self.max_step_mm,
                "r_mm": self.plant.r_mm, "dt_s": self.plant.dt_s,
                "max_bend_deg": self.plant.max_bend_deg}

    def home(self, reset: bool, seed: int | None) -> Reading:
        return self._reading(self.plant.reset(seed) if reset else self.plant.home())

    def move(self, dq_mm: np.ndarray) -> Reading:
        return self._reading(self.plant.step(dq_mm))

    def read(self) -> Reading:
        return self._reading(self.plant.last)

    def stop(self) -> None:
        # a simulated plant holds its pose between steps: there is no motion to halt
        return None

    @staticmethod
    def _reading(obs) -> Reading:
        return Reading(t_s=obs.t_s, tip_mm=obs.tip_mm, q_mm=obs.q_mm,
                       motors_mm=motors_mm_from_q(obs.q_mm), contact_N=obs.contact_N,
                       payload_g=obs.payload_g, backbone_mm=obs.backbone_mm,
                       clamped=obs.clamped)
