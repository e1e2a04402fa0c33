"""The dynamic twin: the twin's robot in MuJoCo behind the one Plant interface.

Each control period the guarded command passes the twin's actuation delay and backlash
(madqn.robot.effects, reused), becomes four motor pulls (cable-actuator controls) and
MuJoCo integrates the period in substeps (``mj_step(model, data, nstep)``, the cables
relinearised every ``cable_update_substeps``: see :meth:`MujocoPlant.set_cables`); the tracker
(reused) then measures the tip. A fractional loop latency is a command that switches at
its time within the period (the older command for the first fraction, then the newer),
not the period-averaged pull the statics use. Dry friction: each cable's ``frictionloss``
is set once a period to ``friction_N + T (1 - exp(-mu sum_j |theta_j|))`` from its current
tension ``T`` (the twin's capstan coefficient ``capstan_mu``). See docs/models.md,
"The dynamic twin".
"""

from __future__ import annotations

import math
from dataclasses import fields

import mujoco
import numpy as np

from madqn.kernels import libm
from madqn.plant import Plant, PlantState
from madqn.robot.chain import Chain, _foam_pen, motor_pulls
from madqn.robot.effects import ActuationDelay, Backlash, EffectsConfig, Tracker
from madqn.robot.mujoco_model import (
    MM,
    DynamicParams,
    build_mjcf,
    cable_ctrl_m,
    cable_linearisation_m,
    hole_offsets_mm,
)
from madqn.robot.scene import RodObstacle
from madqn.robot.twin import NylonParams, SceneParams, SolverParams, TwinPlant, twin_params

# the held rod's control when no rod is deployed: its plane 1 m behind the base, no push
ROD_AWAY_M = -1.0


class MujocoPlant(Plant):
    """The 16-disk PA12 robot with inertia, damping, cable friction and a hung payload.

    Takes the twin's parameter groups plus :class:`DynamicParams`; :meth:`from_params` the
    same values by flat name (``make_plant("mujoco", payload_g=30, string_mm=40, ...)``).
    The scene: free space, the foam, or the rod (force-controlled, the default, or
    position-held), each as the twin defines it.
    ``mjcf_xml`` is the generated model with the cables as spatial tendons (save it and
    open it in MuJoCo's viewer); ``model`` is the one run, the same robot with the cables
    as joint-space tendons linearised about the current pose (the same forces there).
    """

    name = "mujoco"

    @classmethod
    def from_params(cls, effects: bool = True, **params) -> MujocoPlant:
        """Build from flat names: the twin's (:func:`twin_params`) and DynamicParams'."""
        dyn_names = {f.name for f in fields(DynamicParams)}
        dyn = {k: v for k, v in params.items() if k in dyn_names and v is not None}
        rest = {k: v for k, v in params.items() if k not in dyn_names}
        return cls(*twin_params(effects, **rest), DynamicParams(**dyn))

    @classmethod
    def parameter_defaults(cls) -> dict:
        """Every flat name :meth:`from_params` takes, with its default."""
        return {**TwinPlant.parameter_defaults(),
                **{f.name: f.default for f in fields(DynamicParams)}}

    def __init__(self, robot: NylonParams | None = None, scene: SceneParams | None = None,
                 effects: EffectsConfig | None = None, solver: SolverParams | None = None,
                 dynamic: DynamicParams | None = None):
        robot, scene = robot or NylonParams(), scene or SceneParams()
        self.effects, solver = effects or EffectsConfig(), solver or SolverParams()
        self.dynamic = dynamic or DynamicParams()
        if scene.payload_from_s > 0 and scene.payload_g > 0:
            raise NotImplementedError("a payload hung during the run (payload_from_s > 0) "
                                      "on plant=mujoco; hang it from the start")
        super().__init__(dt_s=solver.dt_s, r_mm=robot.r_mm, q_limit_mm=robot.cable_travel_mm,
                         per_motor=True)
        self.params, self.payload_g = robot, float(scene.payload_g)
        self.n_disks = int(robot.n_disks)
        held = scene.scene == "rod" and scene.rod_mode == "position"
        self.mjcf_xml = build_mjcf(robot, self.dynamic, scene.gravity, self.payload_g,
                                   rod_disk=robot.n_disks // 2 if held else None,
                                   rod_k_N_per_mm=scene.rod_k_N_per_mm,
                                   foam=scene.scene == "foam")
        # the model run: the same robot with the cables as joint-space tendons linearised
        # every cable_update_substeps substeps (docs/models.md, "Numerics")
        self.model = mujoco.MjModel.from_xml_string(
            build_mjcf(robot, self.dynamic, scene.gravity, self.payload_g,
                       rod_disk=robot.n_disks // 2 if held else None,
                       rod_k_N_per_mm=scene.rod_k_N_per_mm, foam=scene.scene == "foam",
                       cables="fixed"))
        self._rho_mm = hole_offsets_mm(robot)
        self._wrap = np.array([self.model.tendon_adr[i] + np.arange(self.n_disks)
                               for i in range(4)])
        self._cable_ctrl = np.zeros(4)  # the spatial cables' controls, m
        self.data = mujoco.MjData(self.model)
        n_sub = solver.dt_s / self.dynamic.timestep_s
        if abs(n_sub - round(n_sub)) > 1e-9 * n_sub:
            raise ValueError(f"timestep_s {self.dynamic.timestep_s} does not divide the "
                             f"control period {solver.dt_s} s")
        self.n_substeps = int(round(n_sub))
        self._z_top_m = (0.5 * robot.gap_mm + robot.disk_mm) * MM
        self._bodies = np.arange(1, self.n_disks + 1)  # disk bodies 1..n (0 is the world)
        self._tip = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, "tip")
        self._hook = (mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, "hook")
                      if self.payload_g > 0 and not self.dynamic.payload_rigid else -1)
        # the rest pose (q = 0) is the chain's statics under the same weights
        self._rest_chain = Chain(np.full(self.n_disks, robot.k_joint_Nmm_per_rad),
                                 robot.gap_mm, robot.disk_mm, robot.r_mm,
                                 robot.k_cable_N_per_mm, robot.pretension_N,
                                 stop_deg=robot.stop_deg, max_iter=solver.max_newton_iter)
        # the twin's scene (payload, the rod's windows and ramps) and its loads at t = 0
        self.scene = TwinPlant(robot, scene, EffectsConfig.off(), solver).scene
        self._weights = self.scene.loads(0.0, self.n_disks, robot.disk_g)[0]
        # the position-held rod: the twin's plane logic (RodObstacle), once a period
        self.rod = RodObstacle(self.scene, scene.rod_k_N_per_mm) if held else None
        self._rod_act = self.model.nu - 1 if held else -1
        self._backbone = np.zeros((self.n_disks + 1, 3))
        self._foam = self.scene.foam_array()  # packed (FOAM_ROWS, 3) or None
        self._foam_act0 = 4 + 2 * self.n_disks  # after the cables and the stops
        self._tau_s = self.dynamic.damping_Nmm_s_per_rad / robot.k_joint_Nmm_per_rad
        whole = math.floor(self.effects.latency_periods(solver.dt_s))
        self.frac = self.effects.latency_periods(solver.dt_s) - whole
        self.delay = ActuationDelay(whole)  # the whole periods; the fraction switches below
        self.backlash = Backlash(self.effects.backlash_mm)
        self.tracker = Tracker(self.effects.noise_mm, self.effects.bias_mm, self.effects.dropout_p)
        self._q_prev = np.zeros(2)

    # -- the model ------------------------------------------------------------------------
    def _reset_model(self, rng: np.random.Generator) -> None:
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        m.tendon_frictionloss[:4] = self.dynamic.friction_N  # the capstan part is per period
        self._push_rod(0.0)
        self._rest_chain.reset()
        self._rest_chain.solve(motor_pulls(np.zeros(2)), self._weights, self._foam)
        d.qpos[:self.n_disks] = self._rest_chain.theta
        self.set_cables(cable_ctrl_m(self.params, motor_pulls(np.zeros(2))))
        mujoco.mj_kinematics(m, d)
        if self._hook >= 0:  # the string hangs along gravity: undo the tip's rotation
            quat = np.empty(4)
            mujoco.mju_negQuat(quat, d.xquat[m.jnt_bodyid[self._hook]])
            adr = m.jnt_qposadr[self._hook]
            d.qpos[adr:adr + 4] = quat
        if self.rod is not None:
            self.rod.reset()
            d.ctrl[self._rod_act] = ROD_AWAY_M
        mujoco.mj_kinematics(m, d)
        self._backbone = self.backbone_mm()
        self._set_foam(self._backbone)
        mujoco.mj_forward(m, d)
        self.delay.reset(np.zeros(2))
        self.backlash.reset(np.zeros(2))
        self.tracker.reset(rng)
        self._q_prev = np.zeros(2)

    def _push_rod(self, t_s: float) -> np.ndarray:
        """Set this period's rod at ``t_s``: the force-mode push (3,) N on its disk, which
        is returned, or the held rod's push (its advance) or plane (held, receding)."""
        d = self.scene.rod_disk
        if self.rod is None:
            f_rod, d_rod, _ = self.scene.rod_at(t_s)
            rod = f_rod * np.asarray(d_rod, dtype=float)
            self.data.xfrc_applied[d, :3] = rod
            return rod
        push, arr = self.rod.prepare(t_s, self._backbone[d])
        self.data.xfrc_applied[d, :3] = push
        if arr is None:
            self.data.ctrl[self._rod_act] = ROD_AWAY_M
        else:  # the plane through c with normal n: control n . c, gear n (world frame)
            self.model.actuator_gear[self._rod_act, :3] = arr[1]
            self.data.ctrl[self._rod_act] = float(arr[1] @ arr[2]) * MM
        return push

    def _set_foam(self, pts_mm: np.ndarray) -> None:
        """Linearise each disk's foam penalty ``1/2 k_f max(pen, 0)^2`` about its point
        now (``pts_mm`` (n+1, 3)): a push along ``-grad pen`` of ``k_f |grad| pen`` that
        grows as ``k_f |grad|^2`` per mm along it, clamped at 0, for the next period. A
        settled robot is at the exact penalty's equilibrium (the chain's)."""
        if self._foam is None:
            return
        kf = self._foam[4, 2]
        for k in range(1, self.n_disks + 1):
            pen, grad, _ = _foam_pen(pts_mm[k], self._foam)
            norm = libm.norm3(grad)
            push = -grad / norm
            a = self._foam_act0 + k - 1
            stiff = kf * norm * norm  # N/mm along the push
            self.model.actuator_gear[a, :3] = push
            self.data.ctrl[a] = kf * norm * pen + stiff * float(push @ pts_mm[k])
            self.model.actuator_biasprm[a, 1] = -stiff / MM
            self.model.actuator_biasprm[a, 2] = -self._tau_s * stiff / MM

    def _foam_force(self, pts_mm: np.ndarray) -> np.ndarray:
        """The foam's force (3,) N on the chain at the points ``pts_mm`` (the chain's)."""
        total = np.zeros(3)
        if self._foam is None:
            return total
        for k in range(1, self.n_disks + 1):
            pen, grad, _ = _foam_pen(pts_mm[k], self._foam)
            if pen > 0.0:
                total -= self._foam[4, 2] * pen * grad
        return total

    def _update_friction(self) -> None:
        """Each cable's frictionloss from its tension now and the wrap angle (capstan)."""
        wrap = 0.0
        for th in self.data.qpos[:self.n_disks]:  # a fixed order, joint by joint
            wrap += abs(float(th))
        loss = 1.0 - math.exp(-self.effects.capstan_mu * wrap)
        tension = -self.data.actuator_force[:4]
        self.model.tendon_frictionloss[:4] = self.dynamic.friction_N + np.maximum(tension,
                                                                                  0.0) * loss

    def set_cables(self, ctrl_m: np.ndarray) -> None:
        """Set the cables' controls (4,) m (:func:`cable_ctrl_m`) and linearise their
        lengths about the joint angles now: the fixed tendons' coefficients are the
        chords' slopes, the controls less the offsets, so each cable's tension and its
        joint torques are the spatial tendon's, exactly at these angles."""
        self._cable_ctrl = np.asarray(ctrl_m, dtype=float)
        coef, offset = cable_linearisation_m(self.params, self._rho_mm,
                                             self.data.qpos[:self.n_disks])
        self.model.wrap_prm[self._wrap] = coef
        self.data.ctrl[:4] = self._cable_ctrl - offset

    def advance(self, n_steps: int) -> None:
        """Integrate ``n_steps`` substeps at the current cable controls, relinearising the
        cables every ``cable_update_substeps`` (counted from this call)."""
        every = int(self.dynamic.cable_update_substeps)
        done = 0
        while done < n_steps:
            if done > 0:
                self.set_cables(self._cable_ctrl)
            chunk = min(every, n_steps - done)
            mujoco.mj_step(self.model, self.data, nstep=chunk)
            done += chunk

    def _run(self, q_mm: np.ndarray, n_steps: int) -> np.ndarray:
        """Hold the motors at the backlash's output for ``q_mm`` for ``n_steps`` substeps."""
        q_act = self.backlash(q_mm)
        if n_steps > 0:
            self.set_cables(cable_ctrl_m(self.params, motor_pulls(q_act)))
            self.advance(n_steps)
        return q_act

    def _solve(self, q_mm: np.ndarray) -> PlantState:
        if self.effects.capstan_mu > 0 or self.dynamic.friction_N > 0:
            self._update_friction()
        # the force-controlled rod pushes disk d's top face (its body's centre of mass, where
        # the chain applies it) with the twin's ramped force at the period's end time
        rod = self._push_rod(self.t_s)
        self._set_foam(self._backbone)
        q_new = self.delay(q_mm)
        if self.frac > 0:  # the older command for the first fraction of the period
            first = int(round(self.frac * self.n_substeps))
            self._run(self._q_prev, first)
            q_act = self._run(q_new, self.n_substeps - first)
        else:
            q_act = self._run(q_new, self.n_substeps)
        self._q_prev = q_new
        if not np.all(np.isfinite(self.data.qpos)):
            raise RuntimeError(f"MuJoCo diverged at t = {self.t_s:.3f} s (timestep "
                               f"{self.dynamic.timestep_s} s); choose a smaller one")
        pts = self.backbone_mm()
        self._backbone = pts
        if self.rod is not None:  # the contact force on the final disk position (the twin's)
            rod = self.rod.settle(pts[self.scene.rod_disk])
        tip = pts[-1].copy()
        foam = self._foam_force(pts)
        return PlantState(true_tip_mm=tip, measured_tip_mm=self.tracker.measure(tip, self.rng),
                          contact_N=libm.norm3(foam) + libm.norm3(rod), backbone_mm=pts,
                          payload_g=self.payload_g,
                          extra={"q_actuated_mm": q_act, "rod_force_N": rod,
                                 "foam_force_N": foam})

    def describe_scene(self) -> dict:
        """JSON-able scene at the current time (as the twin's): gravity, payload, rod."""
        disk = self.backbone_mm()[self.scene.rod_disk]
        state = None if self.rod is None else self.rod.state(disk)
        return self.scene.describe(self.t_s, disk, rod_state=state)

    def backbone_mm(self) -> np.ndarray:
        """Base and the top of each disk (n+1, 3), mm (the chain's points)."""
        d = self.data
        pts = np.zeros((self.n_disks + 1, 3))
        xmat = d.xmat[self._bodies].reshape(-1, 3, 3)
        pts[1:] = (d.xpos[self._bodies] + xmat[:, :, 2] * self._z_top_m) / MM
        return pts

    def tip_now_mm(self) -> np.ndarray:
        """The model's tip (3,) mm at the current substep (no tracker)."""
        return self.data.site_xpos[self._tip] / MM
