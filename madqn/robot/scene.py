"""Scenes: payload, egg-crate foam and rigid rod as loads and contacts over time (DESIGN 3.4).

Frame: robot base at the origin, straight along +z. The default gravity is +y: the robot
lies horizontal and bending toward +y bends it downward (assumption; the paper gives no
direction). The foam lies under the robot: its mean surface is the plane through
``foam.origin_mm`` with outward normal ``n`` (-y, up toward the robot; ``tilt_deg`` turns
it about x), tangents ``u`` = +x and ``v`` (+z untilted); the surface height above that
plane is ``A cos(2 pi u / lambda) cos(2 pi v / lambda)`` and each disk presses it with a
penalty force ``k_f * penetration``. The default (mean surface at y = 9 mm, a peak under
the tip of the straight-ish robot at z = 28 mm, A = 3 mm, lambda = 20 mm, k_f = 0.05 N/mm)
puts the tip region in contact at the paper's targets (0, 8), (0, 16), (10, 16) mm and
along y = 10 and 12 mm, where the tip crosses the foam's peaks and valleys.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from madqn.robot.chain import FOAM_ROWS

SCENES = ("free", "foam", "rod")
G_M_PER_S2 = 9.81


def check_scene(name: str) -> str:
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r}; valid names: {', '.join(SCENES)}")
    return name


def unit(v, what: str, allow_zero: bool = False) -> np.ndarray:
    """Normalise a 3-vector; a zero vector is allowed (no gravity) only if asked."""
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be a finite 3-vector, got {v!r}")
    n = float(np.linalg.norm(a))
    if n == 0.0:
        if allow_zero:
            return a
        raise ValueError(f"{what} must be non-zero")
    return a / n


@dataclass(frozen=True)
class Foam:
    """Egg-crate foam: amplitude (2-5 mm), wavelength (15-25 mm), k_f (0.05-0.3 N/mm)."""

    amplitude_mm: float = 3.0
    wavelength_mm: float = 20.0
    k_N_per_mm: float = 0.05
    origin_mm: tuple[float, float, float] = (0.0, 9.0, 28.0)
    tilt_deg: float = 0.0
    extent_mm: tuple[float, float] = (60.0, 60.0)

    def frame(self) -> np.ndarray:
        """Rows: origin, u, v, outward normal (mm, unit vectors)."""
        a = np.deg2rad(self.tilt_deg)
        u = np.array([1.0, 0.0, 0.0])
        # untilted: normal -y (up toward the robot), v along +z; tilting turns the normal
        # toward -z so the plane faces the tip coming down and back
        nrm = np.array([0.0, -np.cos(a), -np.sin(a)])
        v = np.cross(nrm, u)
        return np.array([self.origin_mm, u, v, nrm], dtype=float)

    def array(self) -> np.ndarray:
        """Packed (5, 3) for the chain kernel."""
        out = np.zeros((FOAM_ROWS, 3))
        out[:4] = self.frame()
        out[4] = (self.amplitude_mm, self.wavelength_mm, self.k_N_per_mm)
        return out


class Scene:
    """Loads on the chain at a time ``t_s``: weights, payload, rod push; foam contact."""

    def __init__(self, name: str = "free", payload_g: float = 0.0, payload_from_s: float = 0.0,
                 gravity=(0.0, 1.0, 0.0), rod_force_N: float = 2.0,
                 rod_contacts_s=((100.0, 100.0), (330.0, 100.0)), rod_disk: int = 8,
                 rod_dirs=((-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)), rod_ramp_s: float = 0.25,
                 foam: Foam | None = None):
        self.name = check_scene(name)
        for what, val in (("payload_g", payload_g), ("rod_force_N", rod_force_N),
                          ("rod_ramp_s", rod_ramp_s)):
            if not (np.isfinite(val) and val >= 0):
                raise ValueError(f"{what} must be finite and >= 0, got {val!r}")
        self.payload_g, self.payload_from_s = float(payload_g), float(payload_from_s)
        self.gravity = unit(gravity, "gravity", allow_zero=True)
        self.rod_force_N, self.rod_ramp_s, self.rod_disk = rod_force_N, rod_ramp_s, int(rod_disk)
        self.rod_contacts_s = tuple((float(a), float(b)) for a, b in rod_contacts_s)
        if any(d <= 0 for _, d in self.rod_contacts_s):
            raise ValueError(f"rod contact durations must be positive: {self.rod_contacts_s}")
        self.rod_dirs = tuple(unit(d, "rod direction") for d in rod_dirs)
        if not self.rod_dirs:
            raise ValueError("need at least one rod direction")
        self.foam = foam if foam is not None else Foam()

    def payload_at(self, t_s: float) -> float:
        """Payload in g hanging at the tip at time ``t_s``."""
        return self.payload_g if t_s >= self.payload_from_s else 0.0

    def rod_at(self, t_s: float) -> tuple[float, np.ndarray, int]:
        """(force N ramped in and out linearly over ``rod_ramp_s``, direction (3,), contact #)."""
        if self.name != "rod":
            return 0.0, self.rod_dirs[0], -1
        for i, (start, dur) in enumerate(self.rod_contacts_s):
            if start <= t_s <= start + dur:
                ramp = 1.0 if self.rod_ramp_s == 0 else min(
                    1.0, (t_s - start) / self.rod_ramp_s, (start + dur - t_s) / self.rod_ramp_s)
                return self.rod_force_N * ramp, self.rod_dirs[i % len(self.rod_dirs)], i
        return 0.0, self.rod_dirs[0], -1

    def loads(self, t_s: float, n_disks: int, disk_g: float) -> tuple[np.ndarray, np.ndarray]:
        """Point forces (n_disks+1, 3) in N on base..tip and the rod's force vector (3,) N."""
        forces = np.zeros((n_disks + 1, 3))
        w = self.gravity * (G_M_PER_S2 * 1e-3)  # N per g
        forces[1:] += disk_g * w
        forces[n_disks] += self.payload_at(t_s) * w
        f_rod, d_rod, _ = self.rod_at(t_s)
        rod = f_rod * d_rod
        forces[self.rod_disk] += rod
        return forces, rod

    def foam_array(self) -> np.ndarray | None:
        return self.foam.array() if self.name == "foam" else None

    def describe(self, t_s: float, rod_point_mm: np.ndarray | None = None) -> dict:
        """JSON-able description for 3D viewers (mm, N, unit vectors)."""
        fr = self.foam.frame()
        f_rod, d_rod, i_rod = self.rod_at(t_s)
        out = {
            "scene": self.name, "t_s": float(t_s), "gravity": self.gravity.tolist(),
            "payload_g": self.payload_at(t_s),
            "foam": None,
            "rod": None,
        }
        if self.name == "foam":
            out["foam"] = {
                "origin_mm": fr[0].tolist(), "u_axis": fr[1].tolist(), "v_axis": fr[2].tolist(),
                "normal": fr[3].tolist(), "amplitude_mm": self.foam.amplitude_mm,
                "wavelength_mm": self.foam.wavelength_mm, "k_N_per_mm": self.foam.k_N_per_mm,
                "extent_mm": list(self.foam.extent_mm),
                "height": "amplitude_mm*cos(2*pi*u/wavelength_mm)*cos(2*pi*v/wavelength_mm)",
            }
        if self.name == "rod":
            tip = None if rod_point_mm is None else np.asarray(rod_point_mm).tolist()
            out["rod"] = {
                "disk": self.rod_disk, "active": f_rod > 0.0, "force_N": f_rod,
                "direction": d_rod.tolist(), "contact_index": i_rod, "contact_point_mm": tip,
                "schedule_s": [list(c) for c in self.rod_contacts_s],
            }
        return out
