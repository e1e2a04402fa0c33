"""Hardware twin of the 8 mm nylon robot: flexure chain + effects + scene behind ``Plant``.

One step: the guarded cable command passes the actuation latency and the backlash, becomes
four motor pulls, and the chain's Newton statics (warm-started) find the shape under the
scene's loads and contacts at ``self.t_s`` (foam; the rod, a 2 N push by default);
the tracker then measures the tip. See docs/models.md for
the parameters and their sources.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from madqn.kernels import libm
from madqn.plant import DT_S, Plant, PlantState
from madqn.robot import cc
from madqn.robot.chain import Chain, kinematics, motor_pulls
from madqn.robot.effects import ActuationDelay, Backlash, EffectsConfig, Tracker, capstan_scale
from madqn.robot.scene import Foam, RodObstacle, Scene


def rod_joint_stiffness(E_rod_MPa: float, rod_d_mm: float, gap_mm: float, n_rods: int = 2) -> float:
    """Joint stiffness ``k_j = n E I / g`` in N mm/rad of ``n_rods`` round rods bridging a gap."""
    d2 = rod_d_mm * rod_d_mm  # products: ``**`` is libm's pow, whose last bit is the CPU's
    inertia_mm4 = np.pi * (d2 * d2) / 64.0
    return n_rods * E_rod_MPa * inertia_mm4 / gap_mm


@dataclass(frozen=True)
class NylonParams:
    """Independent physical parameters of the 16-disk PA12 robot (docs/models.md)."""

    length_mm: float = cc.L_MM  # bending segment length, mm; paper II-A
    n_disks: int = 16  # disks along the segment; paper II-A
    disk_mm: float = 0.8  # disk thickness, mm; DESIGN 3.2
    r_mm: float = cc.R_MM  # cable radius from the axis, mm; assumption (DESIGN 3.1)
    k_cable_N_per_mm: float = 30.0  # cable axial stiffness, N/mm; assumption, mid range
    pretension_N: float = 1.0  # cable pretension, N; assumption, mid range
    E_rod_MPa: float = 1700.0  # Young's modulus of the PA12 flexure rods, MPa; DESIGN 3.2
    rod_d_mm: float = 0.8  # flexure rod diameter, mm; assumption (DESIGN 3.2)
    stop_deg: float = 15.0  # joint angle where the soft stop engages, deg; DESIGN 3.2
    disk_g: float = 0.5  # mass per disk, g; 16 disks = the 8 g robot (paper IV-D)
    # each motor's cable travel, mm; assumption, range 5-8: 7 mm is a little more than the
    # 6.8 mm (r theta) that brings one axis's 8 joints to their stops (120 degrees), so the
    # stops, not the motors, bound the reach in a plane (5.1 mm: the CC model's 90 degrees)
    cable_travel_mm: float = 7.0

    # -- dependent quantities -------------------------------------------------------------
    @property
    def pitch_mm(self) -> float:
        """Disk pitch ``p = L / n``, mm."""
        return self.length_mm / self.n_disks

    @property
    def gap_mm(self) -> float:
        """Flexure gap ``g = p - disk``, mm."""
        return self.pitch_mm - self.disk_mm

    @property
    def k_joint_Nmm_per_rad(self) -> float:
        """Joint stiffness ``k_j = 2 E I / g``, N mm/rad."""
        return rod_joint_stiffness(self.E_rod_MPa, self.rod_d_mm, self.gap_mm)

    def __post_init__(self) -> None:
        if not self.gap_mm > 0:
            raise ValueError(f"disk_mm {self.disk_mm} leaves no gap in a "
                             f"{self.pitch_mm:.3f} mm pitch")


@dataclass(frozen=True)
class SceneParams:
    """The bench around the robot: payload, gravity, foam and rod (docs/models.md)."""

    scene: str = "free"  # free | foam | rod
    payload_g: float = 0.0  # payload at the tip, g; paper IV-D (0, 10, 30)
    payload_from_s: float = 0.0  # time the payload is hung, s
    gravity: tuple = (0.0, 1.0, 0.0)  # unit direction; assumption: robot horizontal, +y down
    rod_force_N: float = 2.0  # rod contact force, N; paper IV-F
    rod_contacts_s: tuple = ((100.0, 100.0), (330.0, 100.0))  # (start, length) s; paper IV-F
    rod_dirs: tuple = ((-1.0, 0.0, 0.0), (0.0, -1.0, 0.0))  # push direction per contact
    rod_ramp_s: float = 0.25  # rod advance and retreat time, s; assumption
    foam: Foam | None = None  # None: the documented Foam defaults
    # force: a force-limited push at rod_force_N ("applied a 2N force", paper IV-F; the
    # default) | position: the rod held where it first pressed ("maintains its position")
    rod_mode: str = "force"
    rod_k_N_per_mm: float = 20.0  # rod contact stiffness (position mode), N/mm; assumption


@dataclass(frozen=True)
class SolverParams:
    """Numerics and the Plant guard, not physics."""

    max_newton_iter: int = 40  # Newton iterations of the statics per step
    dt_s: float = DT_S  # control period, s


_GROUPS = (NylonParams, SceneParams, EffectsConfig, SolverParams)


def twin_params(effects: bool = True, **params) -> tuple[NylonParams, SceneParams,
                                                         EffectsConfig, SolverParams]:
    """Route flat keyword arguments (``rod_d_mm=``, ``backlash_mm=``, ...) to the groups.

    effects: ``False`` starts the effects from :meth:`EffectsConfig.off` (pure statics);
    effect names given explicitly override either base. ``None`` keeps a default.
    """
    known = {f.name: cls for cls in _GROUPS for f in fields(cls)}
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise TypeError(f"unknown twin parameter(s) {unknown}; valid names: {sorted(known)}")
    groups: dict[type, dict] = {cls: {} for cls in _GROUPS}
    for name, value in params.items():
        if value is not None:
            groups[known[name]][name] = value
    base = EffectsConfig() if effects else EffectsConfig.off()
    return (NylonParams(**groups[NylonParams]), SceneParams(**groups[SceneParams]),
            replace(base, **groups[EffectsConfig]), SolverParams(**groups[SolverParams]))


class TwinPlant(Plant):
    """The 16-disk PA12 robot: chain statics, cable effects, tracker, payload/foam/rod.

    Built from its independent parameters (:class:`NylonParams`), the scene, the effects
    and the numerics; :meth:`from_params` takes the same values by flat name.
    ``rod_mode``: ``"force"`` (the default: a force-limited push that presses the disk
    with ``rod_force_N`` wherever it moves) or ``"position"`` (a rigid rod held in place,
    contact stiffness ``rod_k_N_per_mm`` N/mm). The guard clamps each motor to
    ``cable_travel_mm``; the joints' stops bound the bend inside the chain.
    """

    name = "twin"

    @classmethod
    def from_params(cls, effects: bool = True, **params) -> TwinPlant:
        """Build from flat parameter names (what ``make_plant("twin", ...)`` calls)."""
        return cls(*twin_params(effects, **params))

    @classmethod
    def parameter_defaults(cls) -> dict:
        """Every flat name :meth:`from_params` takes, with its default."""
        # the scene's names first, as a lab setting up a served twin reads them
        groups = (SceneParams, NylonParams, EffectsConfig, SolverParams)
        return {**{f.name: f.default for group in groups for f in fields(group)},
                "effects": True}

    def __init__(self, robot: NylonParams | None = None, scene: SceneParams | None = None,
                 effects: EffectsConfig | None = None, solver: SolverParams | None = None):
        robot, scene = robot or NylonParams(), scene or SceneParams()
        self.effects, solver = effects or EffectsConfig(), solver or SolverParams()
        super().__init__(dt_s=solver.dt_s, r_mm=robot.r_mm, q_limit_mm=robot.cable_travel_mm,
                         per_motor=True)
        self.params = robot
        self.k_joint_Nmm_per_rad = robot.k_joint_Nmm_per_rad
        self.chain = Chain(np.full(robot.n_disks, self.k_joint_Nmm_per_rad), robot.gap_mm,
                           robot.disk_mm, robot.r_mm, robot.k_cable_N_per_mm,
                           robot.pretension_N, stop_deg=robot.stop_deg,
                           max_iter=solver.max_newton_iter)
        self.n_disks, self.disk_g = int(robot.n_disks), float(robot.disk_g)
        self.scene = Scene(scene.scene, scene.payload_g, scene.payload_from_s, scene.gravity,
                           scene.rod_force_N, scene.rod_contacts_s, rod_disk=robot.n_disks // 2,
                           rod_dirs=scene.rod_dirs, rod_ramp_s=scene.rod_ramp_s,
                           foam=scene.foam, rod_mode=scene.rod_mode)
        self.rod = (RodObstacle(self.scene, scene.rod_k_N_per_mm)
                    if scene.rod_mode == "position" else None)
        # delay_steps whole periods plus latency_ms, in periods of the control period dt_s
        self.delay = ActuationDelay(self.effects.latency_periods(solver.dt_s))
        self.backlash = Backlash(self.effects.backlash_mm)
        self.tracker = Tracker(self.effects.noise_mm, self.effects.bias_mm, self.effects.dropout_p)
        self._foam = self.scene.foam_array()
        self._backbone = np.zeros((robot.n_disks + 1, 3))

    def _reset_model(self, rng: np.random.Generator) -> None:
        self.chain.reset()
        self._backbone = kinematics(self.chain.theta, self.chain.gap_mm, self.chain.disk_mm,
                                    self.chain.y_na)[0]
        if self.rod is not None:
            self.rod.reset()
        self.delay.reset(np.zeros(2))
        self.backlash.reset(np.zeros(2))
        self.tracker.reset(rng)

    def _solve(self, q_mm: np.ndarray) -> PlantState:
        q_act = self.backlash(self.delay(q_mm))
        forces, rod = self.scene.loads(self.t_s, self.n_disks, self.disk_g)
        d = self.scene.rod_disk
        rod_arr = None
        if self.rod is not None:
            push, rod_arr = self.rod.prepare(self.t_s, self._backbone[d])
            forces[d] += push
        scale = (capstan_scale(self.chain.theta, self.effects.capstan_mu)
                 if self.effects.capstan_mu > 0 else None)
        pts, foam_force = self.chain.solve(motor_pulls(q_act), forces, self._foam, scale,
                                           rod=rod_arr)
        if self.rod is not None:
            rod = self.rod.settle(pts[d])
        self._backbone = pts
        tip = pts[-1].copy()
        contact = libm.norm3(foam_force) + libm.norm3(rod)
        return PlantState(true_tip_mm=tip, measured_tip_mm=self.tracker.measure(tip, self.rng),
                          contact_N=contact, backbone_mm=pts,
                          payload_g=self.scene.payload_at(self.t_s),
                          extra={"q_actuated_mm": q_act, "newton_iterations": self.chain.iterations,
                                 "foam_force_N": foam_force, "rod_force_N": rod})

    def describe_scene(self) -> dict:
        """JSON-able scene at the current time: foam, rod, gravity, payload (mm, N)."""
        disk = self._backbone[self.scene.rod_disk]
        state = None if self.rod is None else self.rod.state(disk)
        return self.scene.describe(self.t_s, disk, rod_state=state)
