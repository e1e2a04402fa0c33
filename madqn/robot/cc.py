"""Constant-curvature kinematics of the 2-DoF cable-driven segment (DESIGN 3.1).

Cable pulls ``q_mm = (q_p, q_y)`` map linearly to bend angles about the two axes,
``theta_x = q_p / r``, ``theta_y = q_y / r``; the segment is a single circular arc of
length ``L``. Every function accepts any leading batch shape ``(..., 2)``.

The map is written in terms of ``h(theta) = L (1 - cos theta) / theta^2`` so that it is
smooth through the straight configuration (no singularity at ``theta = 0``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from madqn.kernels import fdlibm, libm
from madqn.plant import DT_S, NOMINAL_R_MM, Plant, PlantState

L_MM = 30.0  # segment length (paper, Section II-A)
R_MM = NOMINAL_R_MM  # cable offset from the axis for the 8 mm robot (assumption, DESIGN 3.1)
_SERIES_BELOW = 1e-2  # rad; below this the closed forms lose digits to cancellation


@njit(cache=True)
def _h_dh_kernel(theta, length, series_below):
    h = np.empty(theta.shape)
    dh = np.empty(theta.shape)
    for i, t in np.ndenumerate(theta):
        length_mm = length[i]
        if t < series_below:
            t2 = t * t
            h[i] = length_mm * (0.5 - t2 / 24.0 + t2 * t2 / 720.0)
            dh[i] = length_mm * (-1.0 / 12.0 + t2 / 180.0)
        else:  # fdlibm's cos and sin, products for the powers (numpy's ** calls a host pow)
            ct, tt = fdlibm.cos(t), t * t
            h[i] = length_mm * (1.0 - ct) / tt
            dh[i] = length_mm * (t * fdlibm.sin(t) - 2.0 * (1.0 - ct)) / (tt * tt)
    return h, dh


def _h_and_dh(theta: np.ndarray, length_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """Return ``h(theta)`` and ``h'(theta) / theta`` with a series near straight."""
    th = np.asarray(theta, dtype=float)
    length = np.broadcast_to(np.asarray(length_mm, dtype=float), th.shape)
    if th.ndim == 0:
        h, dh = _h_dh_kernel(th.reshape(1), length.reshape(1), _SERIES_BELOW)
        return h[0], dh[0]
    return _h_dh_kernel(th, length, _SERIES_BELOW)


def bend_angles(q_mm: np.ndarray, r_mm: float = R_MM) -> np.ndarray:
    """Bend angles ``(theta_x, theta_y)`` in rad, shape ``(..., 2)``."""
    return np.asarray(q_mm, dtype=float) / r_mm


def tip_mm(q_mm: np.ndarray, length_mm: float = L_MM, r_mm: float = R_MM) -> np.ndarray:
    """Tip position ``(x, y, z)`` in mm for cable pulls ``q_mm`` of shape ``(..., 2)``."""
    t = bend_angles(q_mm, r_mm)
    theta = libm.hypot(t[..., 0], t[..., 1])
    h, _ = _h_and_dh(theta, length_mm)
    small = theta < _SERIES_BELOW
    th = np.where(small, 1.0, theta)
    z_big = length_mm * libm.sin(th) / th
    t2 = theta * theta
    z = np.where(small, length_mm * (1.0 - t2 / 6.0 + t2 * t2 / 120.0), z_big)
    return np.stack([h * t[..., 0], h * t[..., 1], z], axis=-1)


def jacobian(q_mm: np.ndarray, length_mm: float = L_MM, r_mm: float = R_MM) -> np.ndarray:
    """``d(x, y) / d(q_p, q_y)`` in mm/mm, shape ``(..., 2, 2)``.

    In bend angles ``J = h I + (h'/theta) t t^T``; in cable space ``J_q = J / r``.
    """
    t = bend_angles(q_mm, r_mm)
    theta = libm.hypot(t[..., 0], t[..., 1])
    h, dh_t = _h_and_dh(theta, length_mm)
    eye = np.eye(2)
    jac = h[..., None, None] * eye + dh_t[..., None, None] * t[..., :, None] * t[..., None, :]
    return jac / r_mm


def jacobian3(q_mm: np.ndarray, length_mm: float = L_MM, r_mm: float = R_MM) -> np.ndarray:
    """``d(x, y, z) / d(q_p, q_y)`` in mm/mm, shape ``(..., 3, 2)``: :func:`jacobian` and
    the row of ``z = L sin(theta) / theta``, ``dz/dt = L (theta cos - sin) / theta^3 t``."""
    t = bend_angles(q_mm, r_mm)
    theta = libm.hypot(t[..., 0], t[..., 1])
    small = theta < _SERIES_BELOW
    th = np.where(small, 1.0, theta)
    dz_t = np.where(small, length_mm * (-1.0 / 3.0 + theta * theta / 30.0),
                    length_mm * (th * libm.cos(th) - libm.sin(th)) / (th * th * th))
    row = (dz_t[..., None] * t / r_mm)[..., None, :]
    return np.concatenate([jacobian(q_mm, length_mm, r_mm), row], axis=-2)


def inverse(xy_mm: np.ndarray, length_mm: float = L_MM, r_mm: float = R_MM) -> np.ndarray:
    """Cable pulls that put the tip at ``xy_mm`` (shape ``(..., 2)``), bends up to 90 deg+.

    The radial offset ``rho = L (1 - cos theta) / theta`` is monotone in ``theta`` on
    ``[0, 2.33]`` rad, so a safeguarded Newton iteration on ``theta`` is exact there.
    Raises ``ValueError`` for a point outside the reachable disk.
    """
    xy = np.asarray(xy_mm, dtype=float)
    rho = libm.hypot(xy[..., 0], xy[..., 1])
    theta_max = 2.33
    rho_max = length_mm * (1.0 - libm.cos(theta_max)) / theta_max
    if np.any(rho > rho_max):
        raise ValueError(f"target beyond the reachable radius {rho_max:.2f} mm")
    theta = np.clip(2.0 * rho / length_mm, 0.0, theta_max)  # straight-line first guess
    for _ in range(30):
        h, dh_t = _h_and_dh(theta, length_mm)
        f = h * theta - rho  # rho(theta) = h theta
        df = h + dh_t * (theta * theta)  # d(h theta)/dtheta = h + h' theta
        step = f / df
        theta = np.clip(theta - step, 0.0, theta_max)
        if np.all(np.abs(step) < 1e-13):
            break
    phi = libm.arctan2(xy[..., 1], xy[..., 0])
    return np.stack([theta * libm.cos(phi), theta * libm.sin(phi)], axis=-1) * r_mm


def backbone_mm(
    q_mm: np.ndarray, n_points: int = 17, length_mm: float = L_MM, r_mm: float = R_MM
) -> np.ndarray:
    """Points along the arc from base to tip, shape ``(n_points, 3)`` for one ``q_mm`` (2,)."""
    q = np.asarray(q_mm, dtype=float)
    s = np.linspace(0.0, 1.0, n_points)
    # a partial arc of length s L carries the bend s theta: same curvature throughout
    pts = tip_mm(q[None, :] * s[:, None], length_mm * np.maximum(s, 1e-12), r_mm)
    return pts * (s > 0)[:, None]


class CCPlant(Plant):
    """The paper's simulator: an ideal constant-curvature segment, no noise or loads."""

    name = "cc"

    def __init__(self, length_mm: float = L_MM, r_mm: float = R_MM, dt_s: float = DT_S,
                 max_bend_deg: float = 90.0):
        super().__init__(dt_s=dt_s, r_mm=r_mm, max_bend_deg=max_bend_deg)
        self.length_mm = float(length_mm)

    def _reset_model(self, rng: np.random.Generator) -> None:
        pass

    def _solve(self, q_mm: np.ndarray) -> PlantState:
        tip = tip_mm(q_mm, self.length_mm, self.r_mm)
        return PlantState(true_tip_mm=tip, measured_tip_mm=tip,
                          backbone_mm=backbone_mm(q_mm, 17, self.length_mm, self.r_mm))
