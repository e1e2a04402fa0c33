"""Non-ideal effects layered in cable space before the statics, and the tracker (DESIGN 3.2).

Each effect is switchable; the defaults are the middle of DESIGN's ranges:

* actuation latency: the motors execute the command issued ``delay_steps * dt +
  latency_ms`` ago (one period dt = 50 ms at 20 Hz). 0 by default, an assumption: the
  loop's parts (tracker, link, motors) sum to about 10-100 ms, and what of it shows in the
  observation depends on when the server reads the tracker, which the paper does not say
  (docs/models.md, "The loop latency"). A whole number of periods returns that old command
  exactly; a fraction is blended (:class:`ActuationDelay`);
* backlash: a play operator of width ``backlash_mm`` on each cable pair (0.05-0.15 mm);
* capstan friction: the tension reaching the distal disks is
  ``T_distal = T_motor exp(-mu sum_j |theta_j|)`` (mu 0.1-0.2), with the wrap angle taken
  from the previous step's solution, so it acts as a lower effective cable stiffness;
* tracker: Gaussian noise ``noise_mm`` per axis, a registration bias drawn once per reset
  (``bias_mm`` per axis), and a held (dropped) sample with probability ``dropout_p``.

Every random draw uses the generator passed in (the plant's ``self.rng``), so a seed
fixes the observations.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from madqn.kernels import fdlibm

# a latency within this many periods of a whole number is that whole number (so that
# 50 ms at dt = 0.05 s is exactly one period whatever the rounding of 50 / (1000 * 0.05))
WHOLE_PERIOD_TOL = 1e-9


@dataclass(frozen=True)
class EffectsConfig:
    """Effect parameters; ``EffectsConfig.off()`` gives pure statics.

    The actuation latency is ``delay_steps`` whole control periods plus ``latency_ms``:
    ``delay_steps`` is the integer the calibration identifies (docs/calibration.md),
    ``latency_ms`` the loop latency in ms (docs/models.md); :meth:`latency_periods` sums them.
    """

    delay_steps: int = 0
    latency_ms: float = 0.0
    backlash_mm: float = 0.1
    capstan_mu: float = 0.15
    noise_mm: float = 0.1
    bias_mm: float = 0.05
    dropout_p: float = 0.02

    def __post_init__(self) -> None:
        if int(self.delay_steps) != self.delay_steps or self.delay_steps < 0:
            raise ValueError(
                f"delay_steps must be a non-negative integer, got {self.delay_steps!r}")
        for name in ("latency_ms", "backlash_mm", "capstan_mu", "noise_mm", "bias_mm"):
            val = getattr(self, name)
            if not (np.isfinite(val) and val >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {val!r}")
        if not (0.0 <= self.dropout_p < 1.0):
            raise ValueError(f"dropout_p must be in [0, 1), got {self.dropout_p!r}")

    def latency_periods(self, dt_s: float) -> float:
        """The actuation latency in control periods of ``dt_s`` s:
        ``delay_steps + latency_ms / (1000 dt_s)``, snapped to a whole number within
        :data:`WHOLE_PERIOD_TOL`."""
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be positive, got {dt_s!r}")
        extra = float(self.latency_ms) / (1000.0 * float(dt_s))
        if abs(extra - round(extra)) < WHOLE_PERIOD_TOL:
            extra = float(round(extra))
        return int(self.delay_steps) + extra

    @classmethod
    def off(cls) -> EffectsConfig:
        return cls(delay_steps=0, latency_ms=0.0, backlash_mm=0.0, capstan_mu=0.0, noise_mm=0.0,
                   bias_mm=0.0, dropout_p=0.0)


class ActuationDelay:
    """The cable pulls the motors execute ``periods`` control periods after the command.

    ``periods = n + f`` (n whole, 0 <= f < 1). A whole number (f = 0) is a FIFO of n
    commands: it returns the command of n periods ago, exactly. Otherwise the motors hold
    the command of n + 1 periods ago for the first fraction f of the period and the one of
    n periods ago for the rest; the twin is quasi-static per step and the tracker's
    exposure is not locked to the command, so the step takes the pull averaged over the
    period, ``(1 - f) q[k - n] + f q[k - n - 1]`` (the expectation of the pull at an
    exposure time uniform over the period).
    """

    def __init__(self, periods: float):
        periods = float(periods)
        if not (np.isfinite(periods) and periods >= 0):
            raise ValueError(f"the actuation latency must be finite and >= 0 periods, "
                             f"got {periods!r}")
        self.whole = int(np.floor(periods))
        self.frac = periods - self.whole
        self.steps = self.whole  # the whole periods (the FIFO's length when frac is 0)
        self._queue: deque[np.ndarray] = deque()

    def reset(self, q_mm: np.ndarray) -> None:
        n = self.whole + (1 if self.frac > 0 else 0)
        self._queue = deque(np.array(q_mm, dtype=float) for _ in range(n))

    def __call__(self, q_mm: np.ndarray) -> np.ndarray:
        if self.frac == 0:
            if self.steps == 0:
                return np.asarray(q_mm, dtype=float)
            self._queue.append(np.array(q_mm, dtype=float))
            return self._queue.popleft()
        self._queue.append(np.array(q_mm, dtype=float))
        older = self._queue.popleft()  # the command of n + 1 periods ago
        return (1.0 - self.frac) * self._queue[0] + self.frac * older


class Backlash:
    """Play operator per cable pair: the output moves only once the input leaves a band
    of width ``width_mm`` around it (lost motion on each reversal)."""

    def __init__(self, width_mm: float):
        self.half_mm = 0.5 * float(width_mm)
        self.y_mm = np.zeros(2)

    def reset(self, q_mm: np.ndarray) -> None:
        self.y_mm = np.array(q_mm, dtype=float)

    def __call__(self, q_mm: np.ndarray) -> np.ndarray:
        self.y_mm = np.clip(self.y_mm, q_mm - self.half_mm, q_mm + self.half_mm)
        return self.y_mm.copy()


def capstan_scale(theta_rad: np.ndarray, mu: float, n_cables: int = 4) -> np.ndarray:
    """Distal-to-motor tension ratio (n_cables,) for the wrap angle ``sum |theta_j|``.

    Every cable turns through each joint's angle, whichever side of the joint it runs on.
    """
    wrap = 0.0
    for th in np.asarray(theta_rad, dtype=float).ravel():  # a fixed order, joint by joint
        wrap += abs(float(th))
    return np.full(n_cables, fdlibm.exp(-mu * wrap))


class Tracker:
    """Optical tracker: noise, registration bias, held samples. Output (3,) in mm."""

    def __init__(self, noise_mm: float, bias_mm: float, dropout_p: float):
        self.noise_mm, self.bias_sd_mm, self.dropout_p = noise_mm, bias_mm, dropout_p
        self.bias_mm = np.zeros(3)
        self._held: np.ndarray | None = None

    def reset(self, rng: np.random.Generator) -> None:
        self.bias_mm = rng.normal(0.0, self.bias_sd_mm, 3) if self.bias_sd_mm > 0 else np.zeros(3)
        self._held = None

    def measure(self, true_tip_mm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self._held is not None and self.dropout_p > 0 and rng.random() < self.dropout_p:
            return self._held.copy()
        noise = rng.normal(0.0, self.noise_mm, 3) if self.noise_mm > 0 else np.zeros(3)
        self._held = np.asarray(true_tip_mm, dtype=float) + self.bias_mm + noise
        return self._held.copy()
