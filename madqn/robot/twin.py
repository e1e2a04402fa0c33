"""Hardware twin of the 8 mm nylon robot: flexure chain + effects + scene behind ``Plant``.

One step: the guarded cable command passes the actuation delay and the backlash, becomes
four motor pulls, and the chain's Newton statics (warm-started) find the shape under the
scene's loads and contacts at ``self.t_s`` (foam; the rod, held in position by default);
the tracker then measures the tip. See docs/models.md for
the parameters and their sources.
"""

from __future__ import annotations

import numpy as np

from madqn.plant import DT_S, Plant, PlantState
from madqn.robot import cc
from madqn.robot.chain import Chain, kinematics, motor_pulls
from madqn.robot.effects import ActuationDelay, Backlash, EffectsConfig, Tracker, capstan_scale
from madqn.robot.scene import Foam, RodObstacle, Scene


def rod_joint_stiffness(E_rod_MPa: float, rod_d_mm: float, gap_mm: float, n_rods: int = 2) -> float:
    """Joint stiffness ``k_j = n E I / g`` in N mm/rad of ``n_rods`` round rods bridging a gap."""
    inertia_mm4 = np.pi * rod_d_mm**4 / 64.0
    return n_rods * E_rod_MPa * inertia_mm4 / gap_mm


class TwinPlant(Plant):
    """The 16-disk PA12 robot: chain statics, cable effects, tracker, payload/foam/rod.

    ``rod_mode``: ``"position"`` (rigid rod held in place, contact stiffness
    ``rod_k_N_per_mm`` N/mm) or ``"force"`` (the commanded push as a point load).
    """

    name = "twin"

    def __init__(self, payload_g: float = 0.0, payload_from_s: float = 0.0, scene: str = "free",
                 gravity=(0.0, 1.0, 0.0), rod_force_N: float = 2.0,
                 rod_contacts_s=((100.0, 100.0), (330.0, 100.0)),
                 rod_dirs=((-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)), rod_ramp_s: float = 0.25,
                 foam: Foam | None = None, effects: bool = True,
                 delay_steps: int | None = None, backlash_mm: float | None = None,
                 capstan_mu: float | None = None, noise_mm: float | None = None,
                 bias_mm: float | None = None, dropout_p: float | None = None,
                 length_mm: float = cc.L_MM, n_disks: int = 16, disk_mm: float = 0.8,
                 r_mm: float = cc.R_MM, k_cable_N_per_mm: float = 30.0, pretension_N: float = 1.0,
                 E_rod_MPa: float = 1700.0, rod_d_mm: float = 0.8, stop_deg: float = 15.0,
                 disk_g: float = 0.5, max_newton_iter: int = 40, dt_s: float = DT_S,
                 max_bend_deg: float = 90.0, rod_mode: str = "position",
                 rod_k_N_per_mm: float = 20.0):
        super().__init__(dt_s=dt_s, r_mm=r_mm, max_bend_deg=max_bend_deg)
        pitch_mm = length_mm / n_disks
        gap_mm = pitch_mm - disk_mm
        if not gap_mm > 0:
            raise ValueError(f"disk_mm {disk_mm} leaves no gap in a {pitch_mm:.3f} mm pitch")
        self.k_joint_Nmm_per_rad = rod_joint_stiffness(E_rod_MPa, rod_d_mm, gap_mm)
        self.chain = Chain(np.full(n_disks, self.k_joint_Nmm_per_rad), gap_mm, disk_mm, r_mm,
                           k_cable_N_per_mm, pretension_N, stop_deg=stop_deg,
                           max_iter=max_newton_iter)
        self.n_disks, self.disk_g = int(n_disks), float(disk_g)
        self.scene = Scene(scene, payload_g, payload_from_s, gravity, rod_force_N, rod_contacts_s,
                           rod_disk=n_disks // 2, rod_dirs=rod_dirs, rod_ramp_s=rod_ramp_s,
                           foam=foam, rod_mode=rod_mode)
        self.rod = RodObstacle(self.scene, rod_k_N_per_mm) if rod_mode == "position" else None
        base = EffectsConfig() if effects else EffectsConfig.off()
        self.effects = base.with_overrides(delay_steps=delay_steps, backlash_mm=backlash_mm,
                                           capstan_mu=capstan_mu, noise_mm=noise_mm,
                                           bias_mm=bias_mm, dropout_p=dropout_p)
        self.delay = ActuationDelay(self.effects.delay_steps)
        self.backlash = Backlash(self.effects.backlash_mm)
        self.tracker = Tracker(self.effects.noise_mm, self.effects.bias_mm, self.effects.dropout_p)
        self._foam = self.scene.foam_array()
        self._backbone = np.zeros((n_disks + 1, 3))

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
        contact = float(np.linalg.norm(foam_force) + np.linalg.norm(rod))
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
