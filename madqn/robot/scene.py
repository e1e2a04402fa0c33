"""Scenes: payload, egg-crate foam and rigid rod as loads and contacts over time (DESIGN 3.4).

Frame: robot base at the origin, straight along +z. The default gravity is +y: the robot
lies horizontal and bending toward +y bends it downward (assumption; the paper gives no
direction). The foam lies under the robot: its mean surface is the plane through
``foam.origin_mm`` with outward normal ``n`` (-y, up toward the robot; ``tilt_deg`` turns
it about x), tangents ``u`` = +x and ``v`` (+z untilted); the surface height above that
plane is ``A cos(2 pi u / lambda) cos(2 pi v / lambda)`` and each disk presses it with a
penalty force ``k_f * penetration``. The default (mean surface at y = 9 mm, a peak under
the tip of the straight-ish robot at z = 28 mm, A = 3 mm, lambda = 25 mm, about the
one-inch pitch of convoluted "egg crate" foam, k_f = 0.05 N/mm) puts the tip region in
contact at the paper's targets (0, 8), (0, 16), (10, 16) mm with forces of about 0.1, 1
and 1.6 N ("selected to ensure the robot was in contact and pressed the foam with varying
degree of forces") and along y = 10 and 12 mm, where the tip crosses the foam's peaks and
valleys; a plain servo on the noiseless twin reaches every target (tests/test_reach.py).
At lambda = 20 mm a peak beside (10, 16) makes the robot snap over it: no bend holds the
tip there.

The rod (paper IV-F) acts on disk ``rod_disk`` along its push direction ``n`` during each
contact window, ramped over ``rod_ramp_s`` at both ends. ``rod_mode="force"`` (the
default) is a force-limited push: the rod presses with the commanded force wherever the
disk moves ("applied a 2N force"), so the logged contact force stays at 2 N while the
robot moves under it. ``rod_mode="position"`` (the rig's other reading: the rod
"maintains its position for some time before receding") makes it a rigid flat-ended
obstacle, see :class:`RodObstacle`; its force then follows the robot's motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from madqn.kernels import fdlibm, libm
from madqn.robot.chain import FOAM_ROWS, ROD_ROWS

SCENES = ("free", "foam", "rod")
ROD_MODES = ("position", "force")
G_M_PER_S2 = 9.81


def check_scene(name: str) -> str:
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r}; valid names: {', '.join(SCENES)}")
    return name


def check_rod_mode(name: str) -> str:
    if name not in ROD_MODES:
        raise ValueError(f"unknown rod_mode {name!r}; valid names: {', '.join(ROD_MODES)}")
    return name


def unit(v, what: str, allow_zero: bool = False) -> np.ndarray:
    """Normalise a 3-vector; a zero vector is allowed (no gravity) only if asked."""
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be a finite 3-vector, got {v!r}")
    n = libm.norm3(a)
    if n == 0.0:
        if allow_zero:
            return a
        raise ValueError(f"{what} must be non-zero")
    return a / n


@dataclass(frozen=True)
class Foam:
    """Egg-crate foam: amplitude (2-5 mm), wavelength (15-25 mm), k_f (0.05-0.3 N/mm)."""

    amplitude_mm: float = 3.0
    wavelength_mm: float = 25.0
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
        nrm = np.array([0.0, -fdlibm.cos(a), -fdlibm.sin(a)])
        v = np.cross(nrm, u)
        return np.array([self.origin_mm, u, v, nrm], dtype=float)

    def array(self) -> np.ndarray:
        """Packed (5, 3) for the chain kernel."""
        out = np.zeros((FOAM_ROWS, 3))
        out[:4] = self.frame()
        out[4] = (self.amplitude_mm, self.wavelength_mm, self.k_N_per_mm)
        return out


class Scene:
    """Loads on the chain at a time ``t_s``: weights, payload, rod push; foam contact.

    ``rod_force_N`` N, ``rod_contacts_s`` (start s, duration s) windows, ``rod_dirs`` unit
    push directions used in turn, ``rod_ramp_s`` s, ``rod_mode`` one of ``ROD_MODES``.
    """

    def __init__(self, name: str = "free", payload_g: float = 0.0, payload_from_s: float = 0.0,
                 gravity=(0.0, 1.0, 0.0), rod_force_N: float = 2.0,
                 rod_contacts_s=((100.0, 100.0), (330.0, 100.0)), rod_disk: int = 8,
                 rod_dirs=((-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)), rod_ramp_s: float = 0.25,
                 foam: Foam | None = None, rod_mode: str = "force"):
        self.name = check_scene(name)
        self.rod_mode = check_rod_mode(rod_mode)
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

    def rod_phase(self, t_s: float) -> tuple[str, float, np.ndarray, int]:
        """(phase, ramp fraction 0..1, push direction (3,), contact #) at ``t_s``.

        Phase ``"advance"`` over the first ``rod_ramp_s`` of a window (fraction rising
        0 -> 1), ``"recede"`` over the last (falling 1 -> 0), ``"hold"`` in between and
        ``"off"`` outside the windows (contact # -1).
        """
        if self.name == "rod":
            for i, (start, dur) in enumerate(self.rod_contacts_s):
                if start <= t_s <= start + dur:
                    d = self.rod_dirs[i % len(self.rod_dirs)]
                    if self.rod_ramp_s == 0:
                        return "hold", 1.0, d, i
                    a, b = (t_s - start) / self.rod_ramp_s, (start + dur - t_s) / self.rod_ramp_s
                    if min(a, b) >= 1.0:
                        return "hold", 1.0, d, i
                    return ("advance", a, d, i) if a <= b else ("recede", b, d, i)
        return "off", 0.0, self.rod_dirs[0], -1

    def rod_at(self, t_s: float) -> tuple[float, np.ndarray, int]:
        """(commanded force N ramped in and out linearly over ``rod_ramp_s``, direction (3,),
        contact #)."""
        _, frac, d, i = self.rod_phase(t_s)
        return self.rod_force_N * frac, d, i

    def loads(self, t_s: float, n_disks: int, disk_g: float) -> tuple[np.ndarray, np.ndarray]:
        """Point forces (n_disks+1, 3) in N on base..tip and the force-mode rod push (3,) N.

        In position mode the rod is a contact (:class:`RodObstacle`), not a load here.
        """
        forces = np.zeros((n_disks + 1, 3))
        w = self.gravity * (G_M_PER_S2 * 1e-3)  # N per g
        forces[1:] += disk_g * w
        forces[n_disks] += self.payload_at(t_s) * w
        rod = np.zeros(3)
        if self.rod_mode == "force":
            f_rod, d_rod, _ = self.rod_at(t_s)
            rod = f_rod * d_rod
            forces[self.rod_disk] += rod
        return forces, rod

    def foam_array(self) -> np.ndarray | None:
        return self.foam.array() if self.name == "foam" else None

    def describe(self, t_s: float, rod_point_mm: np.ndarray | None = None,
                 rod_state: dict | None = None) -> dict:
        """JSON-able description for 3D viewers (mm, N, unit vectors).

        ``rod_point_mm``: where the rod's end meets the robot axis; ``rod_state``: a
        position-held rod's :meth:`RodObstacle.state` (overrides force and activity).
        """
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
                "disk": self.rod_disk, "mode": self.rod_mode, "active": f_rod > 0.0,
                "force_N": f_rod, "command_N": f_rod, "direction": d_rod.tolist(),
                "contact_index": i_rod, "contact_point_mm": tip, "position_mm": tip,
                "schedule_s": [list(c) for c in self.rod_contacts_s],
            }
            out["rod"].update(rod_state or {})
        return out


class RodObstacle:
    """The rod held in position: a rigid flat end on disk ``scene.rod_disk``'s centre.

    Contact energy ``1/2 k max(n . (c - p), 0)^2`` N mm (``k`` N/mm, push direction ``n``,
    rod plane point ``c`` mm, disk point ``p`` mm), solved inside the chain's Newton
    statics. Per window: ``touch`` is the disk's position on the step before (the plane
    that just touches it). While advancing, the rod sits at the depth where the contact
    force is the ramped command ``frac * F`` at the current cable pulls. That depth needs
    no search: the half-space pushes only along ``n``, so the equilibrium pressing with
    ``frac * F`` is the one under the point load ``frac * F n``; one solve with that load
    gives ``p`` and the plane follows as ``c = p + (frac F / k) n``. The rod then holds
    the plane reached at the end of the ramp (the contact force follows the robot) and
    recedes linearly back to ``touch`` over the closing ramp; outside the windows it is gone.
    """

    def __init__(self, scene: Scene, k_N_per_mm: float):
        if not (np.isfinite(k_N_per_mm) and k_N_per_mm > 0):
            raise ValueError(f"rod_k_N_per_mm must be positive, got {k_N_per_mm!r}")
        self.scene, self.k_N_per_mm = scene, float(k_N_per_mm)
        self.reset()

    def reset(self) -> None:
        """No rod deployed (the next window starts afresh)."""
        self.window, self.phase, self.frac = -1, "off", 0.0
        self.normal, self.touch, self.held, self.plane = (np.zeros(3) for _ in range(4))
        self.held_frac, self.force = 0.0, np.zeros(3)

    def prepare(self, t_s: float,
                disk_before_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """This step's point load (3,) N on the disk and the contact array (ROD_ROWS, 3),
        or None; ``disk_before_mm`` (3,) is the disk's position on the previous step."""
        phase, frac, n, idx = self.scene.rod_phase(t_s)
        if idx >= 0 and idx != self.window:  # a new window: the plane starts just touching
            self.normal, self.touch = n, np.array(disk_before_mm, dtype=float)
            self.held, self.held_frac = self.touch.copy(), 0.0
        if phase != "off" and frac > self.held_frac + 1e-9:  # short of the depth: the ramp
            # is on, or its end fell between two steps
            phase = "advance"
        self.window, self.phase, self.frac = idx, phase, frac
        if phase == "off":
            return np.zeros(3), None
        if phase == "advance":
            return frac * self.scene.rod_force_N * n, None
        s = 1.0 if phase == "hold" else (frac / self.held_frac if self.held_frac > 0 else 0.0)
        self.plane = self.touch + s * (self.held - self.touch)
        out = np.zeros((ROD_ROWS, 3))
        out[0, :2] = self.k_N_per_mm, self.scene.rod_disk
        out[1], out[2] = self.normal, self.plane
        return np.zeros(3), out

    def settle(self, disk_mm: np.ndarray) -> np.ndarray:
        """Contact force (3,) N of the rod on the solved disk position ``disk_mm`` (3,)."""
        if self.phase == "off":
            self.force = np.zeros(3)
        elif self.phase == "advance":
            f = self.frac * self.scene.rod_force_N
            self.plane = np.asarray(disk_mm, dtype=float) + (f / self.k_N_per_mm) * self.normal
            self.held, self.held_frac, self.force = self.plane.copy(), self.frac, f * self.normal
        else:
            pen = float(self.normal @ (self.plane - disk_mm))
            self.force = self.k_N_per_mm * max(pen, 0.0) * self.normal
        return self.force

    def state(self, disk_mm: np.ndarray) -> dict:
        """JSON-able rod state for :meth:`Scene.describe` at the solved disk point ``disk_mm``
        (3,): ``position_mm`` is the point of the rod plane nearest it (where the rod's end
        meets the robot axis), ``depth_mm`` the advance past the touching plane (None when
        no rod is deployed), ``force_N`` the contact force of the last solve."""
        if self.phase == "off":
            return {"active": False, "force_N": 0.0, "depth_mm": None,
                    "k_N_per_mm": self.k_N_per_mm}
        p = np.asarray(disk_mm, dtype=float)
        point = (p + float(self.normal @ (self.plane - p)) * self.normal).tolist()
        return {"active": True, "force_N": libm.norm3(self.force),
                "position_mm": point, "contact_point_mm": point,
                "depth_mm": float(self.normal @ (self.plane - self.touch)),
                "k_N_per_mm": self.k_N_per_mm}
