"""The twin's robot as an MJCF model: 16 disks with inertia, flexure joints, four cables.

Generated from the twin's own parameters (:class:`~madqn.robot.twin.NylonParams`, the
scene's gravity and payload) and the dynamic ones (:class:`DynamicParams`); nothing is a
hand-kept copy. The geometry is the chain's (madqn.robot.chain): body ``j`` has its frame
at pivot ``j`` (hinge about +y for a pitch joint, -x for a yaw joint, so a positive angle
bends toward +x / +y), its disk from ``g/2`` to ``g/2 + disk`` above the pivot, and each
cable runs through one site per disk face, so its length is the chain's sum of chords plus
``n disk``. Units in the MJCF are SI (m, kg, s, N); the twin's are mm, g, N.

Forces reproduced exactly as the twin's energy defines them:

* joint springs ``k_j`` (``stiffness``, ``springref`` 0);
* soft stops ``k_s max(|theta| - theta_s, 0)``: two affine actuators per joint whose force
  is clamped to one sign (``k_s = 20 mean(k_j)``, the chain's ``k_stop_factor``); MuJoCo's
  joint limits are constraints with their own impedance, so they are not used;
* cables that only pull (spatial tendons, or joint-space ones linearised about the pose
  now, :func:`cable_linearisation_m`): a position actuator on each tendon, ``kp = k_c``,
  force clamped to ``<= 0`` (a tension), its control the rest length less the motor pull and the
  pretension stretch, so the tension is ``k_c max(e, 0)`` with the chain's stretch ``e``;
* the weights at the points where the twin applies them: each disk's mass centred on its
  top face, the payload at the tip (rigid) or hung from it on a string (a ball joint).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from madqn.robot.scene import G_M_PER_S2
from madqn.robot.twin import NylonParams

MM = 1e-3  # m per mm
# the chain's soft-stop stiffness in multiples of the mean joint stiffness (Chain's default)
K_STOP_FACTOR = 20.0
# force bound of the one-sided actuators (cables, stops), N or N m: unbounded in practice
BIG_FORCE = 1e6
INTEGRATORS = ("Euler", "implicit", "implicitfast", "RK4")


@dataclass(frozen=True)
class DynamicParams:
    """What the quasi-static twin lacks: inertia, damping, dry friction, the hung payload.

    Every default and range with its reasoning in docs/models.md, "The dynamic twin".
    """

    damping_Nmm_s_per_rad: float = 0.2  # joint viscous damping (PA12 flexure loss), N mm s/rad
    swing_damping_Nmm_s_per_rad: float = 0.05  # the string's hook (air, knot), N mm s/rad
    friction_N: float = 0.0  # constant dry friction per cable on top of the capstan part, N
    string_mm: float = 30.0  # string of the hung payload, mm (range 10-50)
    payload_rigid: bool = False  # True: the payload fixed rigidly at the tip
    disk_diameter_mm: float = 8.0  # outer disk diameter (the 8 mm robot, paper II-A), mm
    armature_kg_m2: float = 0.0  # added joint inertia (numerics only; 0: none)
    timestep_s: float = 2.5e-4  # MuJoCo step, s (chosen by the convergence test)
    cable_update_substeps: int = 50  # substeps between the cables' linearisations
    integrator: str = "implicitfast"  # MuJoCo integrator

    def __post_init__(self) -> None:
        for name in ("damping_Nmm_s_per_rad", "swing_damping_Nmm_s_per_rad", "friction_N",
                     "armature_kg_m2"):
            val = getattr(self, name)
            if not (np.isfinite(val) and val >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {val!r}")
        for name in ("string_mm", "disk_diameter_mm", "timestep_s"):
            val = getattr(self, name)
            if not (np.isfinite(val) and val > 0):
                raise ValueError(f"{name} must be positive, got {val!r}")
        if int(self.cable_update_substeps) != self.cable_update_substeps or \
                self.cable_update_substeps < 1:
            raise ValueError("cable_update_substeps must be a positive integer, got "
                             f"{self.cable_update_substeps!r}")
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")


def stop_stiffness_Nmm_per_rad(robot: NylonParams) -> float:
    """The soft stops' stiffness ``k_s = 20 k_j`` (all joints alike on the twin), N mm/rad."""
    return K_STOP_FACTOR * robot.k_joint_Nmm_per_rad


def cable_rest_m(robot: NylonParams) -> float:
    """Tendon length of the straight chain, ``n (g + disk)``, m."""
    return robot.n_disks * (robot.gap_mm + robot.disk_mm) * MM


def cable_ctrl_m(robot: NylonParams, motor_mm: np.ndarray) -> np.ndarray:
    """Position-actuator controls (4,) in m for motor pulls (4,) mm: the tendon length at
    which the cable's stretch ``e = len - n g + u + e_0`` is zero."""
    e0_mm = robot.pretension_N / robot.k_cable_N_per_mm
    return cable_rest_m(robot) - (np.asarray(motor_mm, dtype=float) + e0_mm) * MM


def hole_offsets_mm(robot: NylonParams) -> np.ndarray:
    """Each cable hole's offset (4, n) mm along joint ``j``'s bending direction
    (``axis x z``: +x for a pitch joint, +y for a yaw joint); the chord of joint ``j`` for
    cable ``i`` is ``g cos(theta/2) - 2 rho_ij sin(theta/2)`` (madqn.robot.chain)."""
    n, r = robot.n_disks, robot.r_mm
    holes = np.array([[0.0, r], [r, 0.0], [0.0, -r], [-r, 0.0]])  # (x, y) of motors 1..4
    bend = np.array([[1.0, 0.0] if j % 2 == 0 else [0.0, 1.0] for j in range(n)])
    return holes @ bend.T


def cable_linearisation_m(robot: NylonParams, rho_mm: np.ndarray,
                          theta_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cables' lengths linearised about the joint angles ``theta_rad`` (n,): the
    coefficients ``dL_i/dtheta_j`` (4, n) m/rad and the offsets (4,) m such that
    ``L_i = offset_i + sum_j coef_ij theta_j`` to first order (``L`` the spatial
    tendon's: the chords plus ``n disk``)."""
    return _linearise(robot.gap_mm * MM, robot.n_disks * robot.disk_mm * MM,
                      np.asarray(rho_mm, dtype=float) * MM,
                      np.ascontiguousarray(theta_rad, dtype=float))


@njit(cache=True)
def _linearise(g_m, disks_m, rho_m, theta_rad):
    # scalar libm calls in a fixed order, no fastmath: the same bits on every host
    n = theta_rad.shape[0]
    coef = np.empty((4, n))
    offset = np.full(4, disks_m)
    for j in range(n):
        th = theta_rad[j]
        c, s = math.cos(0.5 * th), math.sin(0.5 * th)
        for i in range(4):
            rho = rho_m[i, j]
            d = -0.5 * g_m * s - rho * c  # d chord / d theta
            coef[i, j] = d
            offset[i] += (g_m * c - 2.0 * rho * s) - d * th
    return coef, offset


def _f(x: float) -> str:
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_f(x) for x in v)


def build_mjcf(robot: NylonParams, dyn: DynamicParams, gravity_dir=(0.0, 1.0, 0.0),
               payload_g: float = 0.0, rod_disk: int | None = None,
               rod_k_N_per_mm: float = 0.0, foam: bool = False, cables: str = "spatial") -> str:
    """The MJCF (a string) of the robot with ``payload_g`` g at its tip.

    gravity_dir: unit direction of gravity in the base frame (the scene's ``gravity``).
    rod_disk: the disk (1..n) a position-held rod presses, or None. The rod is the chain's
    flat end, ``k_r max(n . (c - p), 0)`` along ``n``: an actuator on the disk's top-face
    site, its length ``n . p`` measured from the world origin along the gear ``n`` (set per
    contact window), its control ``n . c``, its force clamped to pushes (``>= 0``).
    foam: one push-only actuator per disk top face (``foam1..n``, site ``top1..n``) whose
    direction, gain and bias the plant sets each period (the foam's linearised penalty).
    cables: "spatial" (tendons through the disk-face sites, the exact chords: the viewer's
    file) or "fixed" (joint-space tendons whose coefficients and offsets the plant sets
    from :func:`cable_linearisation_m`, the same forces to first order, a third the cost).
    """
    if cables not in ("spatial", "fixed"):
        raise ValueError(f"cables must be 'spatial' or 'fixed', got {cables!r}")
    n, gap, disk, r = robot.n_disks, robot.gap_mm * MM, robot.disk_mm * MM, robot.r_mm * MM
    kj = robot.k_joint_Nmm_per_rad * MM  # N m/rad
    ks = stop_stiffness_Nmm_per_rad(robot) * MM
    th_s = float(np.deg2rad(robot.stop_deg))
    m = robot.disk_g * 1e-3  # kg
    rad = 0.5 * dyn.disk_diameter_mm * MM
    # a solid cylinder's inertia about its centre (the weight sits where the twin puts it)
    i_xx = m * (3 * rad**2 + disk**2) / 12.0
    i_zz = 0.5 * m * rad**2
    g = np.asarray(gravity_dir, dtype=float) * G_M_PER_S2
    holes = np.array([[0, r, 0], [r, 0, 0], [0, -r, 0], [-r, 0, 0]])  # motors 1..4
    damp = dyn.damping_Nmm_s_per_rad * MM
    # stiffness-proportional (loss-factor) damping: the stops and the cables get the joints'
    # ratio tau = c / k_j, so every stiff mode is damped alike (and stays stable, h < 2 tau)
    tau_s = dyn.damping_Nmm_s_per_rad / robot.k_joint_Nmm_per_rad
    out = [f'<mujoco model="nylon{n}">',
           f'  <option timestep="{_f(dyn.timestep_s)}" integrator="{dyn.integrator}" '
           f'gravity="{_vec(g)}"><flag contact="disable"/></option>',
           '  <compiler angle="radian" autolimits="true"/>',
           f'  <default><joint stiffness="{_f(kj)}" springref="0" damping="{_f(damp)}" '
           f'armature="{_f(dyn.armature_kg_m2)}"/>'
           f'<geom contype="0" conaffinity="0" rgba="0.8 0.8 0.75 1"/>'
           f'<site size="{_f(0.25 * MM)}"/></default>',
           '  <worldbody>']
    if cables == "spatial":
        out += [f'    <site name="c{i}_base" pos="{_vec(h)}"/>' for i, h in enumerate(holes)]
    out.append('    <site name="origin" pos="0 0 0"/>')
    indent = "    "
    z_bottom, z_top = 0.5 * gap, 0.5 * gap + disk
    for j in range(n):
        pos = (0.0, 0.0, 0.5 * gap) if j == 0 else (0.0, 0.0, gap + disk)
        axis = (0, 1, 0) if j % 2 == 0 else (-1, 0, 0)
        out.append(f'{indent}<body name="disk{j + 1}" pos="{_vec(pos)}">')
        indent += "  "
        out.append(f'{indent}<joint name="j{j}" type="hinge" axis="{_vec(axis)}"/>')
        out.append(f'{indent}<inertial pos="0 0 {_f(z_top)}" mass="{_f(m)}" '
                   f'diaginertia="{_vec((i_xx, i_xx, i_zz))}"/>')
        out.append(f'{indent}<geom type="cylinder" size="{_f(rad)} {_f(0.5 * disk)}" '
                   f'pos="0 0 {_f(0.5 * (z_bottom + z_top))}" mass="0"/>')
        for face, z in (("lo", z_bottom), ("hi", z_top)) if cables == "spatial" else ():
            out += [f'{indent}<site name="c{i}_{j}{face}" pos="{_vec(h + (0, 0, z))}"/>'
                    for i, h in enumerate(holes)]
        if foam:
            out.append(f'{indent}<site name="top{j + 1}" pos="0 0 {_f(z_top)}"/>')
        if rod_disk == j + 1:
            out.append(f'{indent}<site name="rod_contact" pos="0 0 {_f(z_top)}"/>')
    out.append(f'{indent}<site name="tip" pos="0 0 {_f(z_top)}"/>')
    out += _payload(indent, z_top, payload_g, dyn, np.asarray(gravity_dir, dtype=float))
    for _ in range(n):
        indent = indent[:-2]
        out.append(f"{indent}</body>")
    out.append("  </worldbody>")
    out.append("  <tendon>")
    for i in range(4):
        if cables == "fixed":  # unit coefficients until the plant's first linearisation
            out.append(f'    <fixed name="cable{i + 1}" frictionloss="{_f(dyn.friction_N)}">'
                       + "".join(f'<joint joint="j{j}" coef="1"/>' for j in range(n))
                       + "</fixed>")
            continue
        sites = [f"c{i}_base"] + [f"c{i}_{j}{face}" for j in range(n) for face in ("lo", "hi")]
        out.append(f'    <spatial name="cable{i + 1}" frictionloss="{_f(dyn.friction_N)}">'
                   + "".join(f'<site site="{s}"/>' for s in sites) + "</spatial>")
    out.append("  </tendon>")
    out.append("  <actuator>")
    kc = robot.k_cable_N_per_mm / MM  # N/m
    for i in range(4):  # tension only: the actuator's force on the tendon is <= 0
        out.append(f'    <position name="motor{i + 1}" tendon="cable{i + 1}" kp="{_f(kc)}" '
                   f'kv="{_f(tau_s * kc)}" forcerange="{_f(-BIG_FORCE)} 0"/>')
    dv = _f(-tau_s * ks)
    for j in range(n):  # soft stops: k_s (theta_s - theta) <= 0 and -k_s (theta_s + theta) >= 0
        out.append(f'    <general name="stop{j}+" joint="j{j}" gainprm="0" biastype="affine" '
                   f'biasprm="{_f(ks * th_s)} {_f(-ks)} {dv}" forcerange="{_f(-BIG_FORCE)} 0"/>')
        out.append(f'    <general name="stop{j}-" joint="j{j}" gainprm="0" biastype="affine" '
                   f'biasprm="{_f(-ks * th_s)} {_f(-ks)} {dv}" forcerange="0 {_f(BIG_FORCE)}"/>')
    for j in range(n if foam else 0):  # the foam's pushes (set per period by the plant)
        out.append(f'    <general name="foam{j + 1}" site="top{j + 1}" refsite="origin" '
                   f'gear="0 -1 0 0 0 0" gainprm="1" biastype="affine" biasprm="0 0 0" '
                   f'forcerange="0 {_f(BIG_FORCE)}"/>')
    if rod_disk is not None:  # the rod's push >= 0, damped like the rest (tau k_r)
        kr = rod_k_N_per_mm / MM
        out.append('    <general name="rod" site="rod_contact" refsite="origin" '
                   'gear="1 0 0 0 0 0" '
                   f'gainprm="{_f(kr)}" biastype="affine" biasprm="0 {_f(-kr)} {_f(-tau_s * kr)}" '
                   f'forcerange="0 {_f(BIG_FORCE)}"/>')
    out.append("  </actuator>")
    out.append("</mujoco>")
    return "\n".join(out) + "\n"


def _payload(indent: str, z_tip: float, payload_g: float, dyn: DynamicParams,
             gravity_dir: np.ndarray) -> list[str]:
    """The payload's body: a point mass at the tip (rigid) or hung on a string (ball joint)."""
    if payload_g <= 0:
        return []
    m = payload_g * 1e-3
    i_pt = m * (1e-3 * MM) ** 2  # a point mass (a 1 um gyration radius keeps M positive)
    if dyn.payload_rigid:
        return [f'{indent}<body name="payload" pos="0 0 {_f(z_tip)}">',
                f'{indent}  <inertial pos="0 0 0" mass="{_f(m)}" '
                f'diaginertia="{_vec((i_pt,) * 3)}"/>',
                f"{indent}</body>"]
    hang = gravity_dir * dyn.string_mm * MM  # the string hangs along gravity when straight
    swing = dyn.swing_damping_Nmm_s_per_rad * MM
    return [f'{indent}<body name="payload" pos="0 0 {_f(z_tip)}">',
            f'{indent}  <joint name="hook" type="ball" stiffness="0" damping="{_f(swing)}" '
            f'armature="0"/>',
            f'{indent}  <inertial pos="{_vec(hang)}" mass="{_f(m)}" '
            f'diaginertia="{_vec((i_pt,) * 3)}"/>',
            f'{indent}  <geom type="sphere" size="{_f(2 * MM)}" pos="{_vec(hang)}" mass="0" '
            f'rgba="0.3 0.3 0.9 1"/>',
            f"{indent}</body>"]
