"""Miniature nitinol notched-tube robot: asymmetric notches, superelastic hysteresis (DESIGN 3.3).

Each joint is one asymmetric notch (depth ``d`` from one side of a 2.2 mm OD / 1.8 mm ID
tube, height ``h``); joints alternate pitch/yaw like the twin, and consecutive notches
of one axis face opposite sides (a notch pair), so the pair bends both ways alike. The
notch bends with constant curvature about the neutral axis of the remaining section
(York, Swaney, Webster): centroid offset ``y_na`` and second moment ``I`` of the
annular segment, joint stiffness ``K = E I / h``.

Superelastic material, per notch: elastic (``M = K (theta - xi)``) until the outer fibre
reaches the loading plateau (450 MPa), then the transformation angle ``xi`` grows on a
soft branch (tangent ``beta K``); on unloading the moment drops elastically to the
unloading plateau (200 MPa) and ``xi`` returns along it: a flag-shaped loop with no
residual bend. Within a step each notch sits on one affine branch; the statics are
solved branch by branch (active set) until every notch is on the branch its angle
implies.
"""

from __future__ import annotations

import math

import numpy as np

from madqn.plant import DT_S, Plant, PlantState
from madqn.robot.chain import Chain, motor_pulls
from madqn.robot.effects import ActuationDelay, EffectsConfig, Tracker
from madqn.robot.scene import Scene


def notch_section(od_mm: float, id_mm: float, depth_mm: float) -> tuple[float, float, float]:
    """Area mm^2, neutral-axis offset from the tube axis mm, and I about it mm^4.

    The remaining section is the outer disk's segment beyond ``c = depth - R_o`` minus the
    inner disk's segment beyond the same line (York et al.'s asymmetric notch).
    """
    ro, ri = od_mm / 2, id_mm / 2
    c = depth_mm - ro
    if not (0.0 <= c < ro):
        raise ValueError(f"notch depth must be in [OD/2, OD), got {depth_mm} mm")

    def segment(rad: float) -> tuple[float, float, float]:
        if c >= rad:
            return 0.0, 0.0, 0.0
        # math's scalar libm, not numpy's CPU-dispatched ufuncs; powers as products
        a = math.acos(c / rad)
        sa, ca, r2 = math.sin(a), math.cos(a), rad * rad
        area = r2 * (a - sa * ca)
        first = 2.0 / 3.0 * (r2 * rad) * (sa * sa * sa)
        second = r2 * r2 / 4.0 * (a - sa * ca + 2.0 * (sa * sa * sa) * ca)
        return area, first, second

    ao, fo, so = segment(ro)
    ai, fi, si = segment(ri)
    area = ao - ai
    ybar = (fo - fi) / area
    inertia = (so - si) - area * ybar**2
    return area, ybar, inertia


class NitinolPlant(Plant):
    """2.2 mm nitinol notched tube with a payload; cable offset ``r_mm`` inside the lumen."""

    name = "nitinol"

    def __init__(self, payload_g: float = 10.0, payload_from_s: float = 0.0,
                 gravity=(0.0, 1.0, 0.0), n_notches: int = 16, od_mm: float = 2.2,
                 id_mm: float = 1.8, depth_frac: float = 0.82, notch_h_mm: float = 0.65,
                 pitch_mm: float = 1.5, r_mm: float = 0.8, E_MPa: float = 50000.0,
                 plateau_load_MPa: float = 450.0, plateau_unload_MPa: float = 200.0,
                 beta: float = 0.1, robot_g: float = 9.0, k_cable_N_per_mm: float = 100.0,
                 pretension_N: float = 0.5, noise_mm: float = 0.1,
                 stop_deg: float | None = None, dt_s: float = DT_S,
                 cable_travel_mm: float = 2.8, latency_ms: float = 0.0):
        # travel (assumption): a cable crosses the n/4 notches cut on its side at the arm
        # r + y_na = 1.70 mm; closing them to their 18.6 deg stop takes 4 x 2 x 1.70 x
        # sin(9.3 deg) = 2.2 mm, plus what its tension spends closing the other axis's
        # notches (their neutral axes lie y_na off the cable): 2.8 mm on the model at 0 g.
        # Past that a pull only folds the other axis, so more travel adds no reach
        super().__init__(dt_s=dt_s, r_mm=r_mm, q_limit_mm=cable_travel_mm,
                         per_motor=True)
        self.length_mm = float(n_notches * pitch_mm)  # nominal length, for the CC model
        if not (0 < beta < 1 and 0 < plateau_unload_MPa < plateau_load_MPa):
            raise ValueError("need 0 < beta < 1 and 0 < unloading < loading plateau")
        depth_mm = depth_frac * od_mm
        _, ybar, inertia = notch_section(od_mm, id_mm, depth_mm)
        self.ybar_mm, self.inertia_mm4 = ybar, inertia
        # the section left by the cut spans from the cut face (depth - OD/2 from the axis)
        # to the outer wall (OD/2): its farthest fibre from the neutral axis is the larger
        # of the two distances (about 0.2 mm), which sets the plateau moments
        self.fibre_mm = max(od_mm / 2 - ybar, ybar - (depth_mm - od_mm / 2))
        # the notch closes when its faces meet at the cut-side rim, OD/2 + y_na from the
        # neutral axis: h = (OD/2 + y_na) theta (the opening side is bounded by strain at a
        # similar angle, so one symmetric stop stands for both)
        self.stop_deg = (float(np.rad2deg(notch_h_mm / (od_mm / 2 + ybar)))
                         if stop_deg is None else float(stop_deg))
        self.K = E_MPa * inertia / notch_h_mm
        self.M_load, self.M_unload = (plateau_load_MPa * inertia / self.fibre_mm,
                                      plateau_unload_MPa * inertia / self.fibre_mm)
        self.h_xi = beta * self.K / (1.0 - beta)  # hardening so the tangent is beta K
        n = int(n_notches)
        # cut side alternates +/- per axis: pitch notches at +x, -x, ...; y_na along bend dir
        side = np.array([1.0 if (j // 2) % 2 == 0 else -1.0 for j in range(n)])
        self.chain = Chain(np.full(n, self.K), notch_h_mm, pitch_mm - notch_h_mm, r_mm,
                           k_cable_N_per_mm, pretension_N, stop_deg=self.stop_deg,
                           y_na_mm=-side * ybar)
        self.scene = Scene("free", payload_g, payload_from_s, gravity)
        self.n, self.disk_g = n, robot_g / n
        self.tracker = Tracker(noise_mm, 0.0, 0.0)
        # the lab's loop latency (docs/models.md, "The loop latency"), as the twin's
        self.delay = ActuationDelay(EffectsConfig(latency_ms=latency_ms).latency_periods(dt_s))
        self.xi = np.zeros(n)

    def _bounds(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Lower/upper admissible xi (n,) at ``theta`` and the plateau moments they follow."""
        Kh = self.K + self.h_xi
        pos = theta >= 0
        lo = np.where(pos, np.maximum(0, (self.K * theta - self.M_load) / Kh),
                      np.minimum(0, (self.K * theta + self.M_unload) / Kh))
        hi = np.where(pos, np.maximum(0, (self.K * theta - self.M_unload) / Kh),
                      np.minimum(0, (self.K * theta + self.M_load) / Kh))
        m_lo = np.where(pos, self.M_load, -self.M_unload)
        m_hi = np.where(pos, self.M_unload, -self.M_load)
        return lo, hi, m_lo, m_hi

    def _branches(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Affine spring (k, theta0) per notch implied by ``theta``, and the new xi."""
        lo, hi, m_lo, m_hi = self._bounds(theta)
        xi = np.clip(self.xi, lo, hi)
        kt = self.K * self.h_xi / (self.K + self.h_xi)
        k = np.full(self.n, self.K)
        th0 = self.xi.copy()
        for bound, m_star in ((lo, m_lo), (hi, m_hi)):
            on = (xi == bound) & (xi != self.xi)
            moving = on & (bound != 0.0)
            k[moving], th0[moving] = kt, -m_star[moving] / self.h_xi
            th0[on & (bound == 0.0)] = 0.0
        return k, th0, xi

    def _reset_model(self, rng: np.random.Generator) -> None:
        self.chain.reset()
        self.tracker.reset(rng)
        self.delay.reset(np.zeros(2))
        self.xi = np.zeros(self.n)

    def _solve(self, q_mm: np.ndarray) -> PlantState:
        forces, _ = self.scene.loads(self.t_s, self.n, self.disk_g)
        u = motor_pulls(self.delay(q_mm))
        k, th0, xi = self._branches(self.chain.theta)
        seen: list[tuple[np.ndarray, np.ndarray]] = []
        frozen = np.zeros(self.n, dtype=bool)
        for _ in range(12):  # active set over the material branches
            pts, _ = self.chain.solve(u, forces, kj=k, th0=th0)
            k_new, th0_new, xi = self._branches(self.chain.theta)
            # a notch that cycles between branches sits at a branch corner: hold it on
            # its elastic branch (xi unchanged this step)
            for k_old, t_old in seen:
                frozen |= (k_new == k_old) & np.isclose(th0_new, t_old, atol=1e-12) & (
                    (k_new != k) | ~np.isclose(th0_new, th0, atol=1e-12))
            k_new[frozen], th0_new[frozen], xi[frozen] = self.K, self.xi[frozen], self.xi[frozen]
            if np.array_equal(k_new, k) and np.allclose(th0_new, th0, atol=1e-12):
                break
            seen.append((k, th0))
            k, th0 = k_new, th0_new
        else:
            raise RuntimeError("nitinol branch selection did not settle in 12 passes")
        self.xi = xi
        tip = pts[-1].copy()
        return PlantState(true_tip_mm=tip, measured_tip_mm=self.tracker.measure(tip, self.rng),
                          backbone_mm=pts, payload_g=self.scene.payload_at(self.t_s),
                          extra={"xi_rad": xi.copy()})
