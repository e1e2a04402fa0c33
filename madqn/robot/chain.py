"""Discrete flexure chain with four cables: energy, derivatives and Newton statics (DESIGN 3.2).

The chain has ``n`` joints (16 on the 8 mm robot) alternating pitch (even ``j``, bending
toward +x) and yaw (odd ``j``, toward +y). Unit ``j`` is half a gap, a pivot, half a gap
and one rigid disk; point ``k`` (``k = 1..n``) is the top of disk ``k``, point 0 the
base. Cable ``i`` (motors 1..4 at +y, +x, -y, -x, radius ``r``) crosses joint ``j`` on
the chord ``g cos(theta_j/2) - 2 rho_ij sin(theta_j/2)``, ``rho_ij`` the hole's offset
along the joint's bending direction, less the pivot's offset ``y_na`` (0 on the twin).

Statics minimise, over the joint angles ``theta`` (n,) in rad,

    E = sum_j 1/2 k_j (theta_j - theta0_j)^2 + stops + sum_i 1/2 c_i k_c max(e_i, 0)^2
        - sum_k F_k . p_k + sum_k 1/2 k_f max(pen_k, 0)^2
        + 1/2 k_r max(n . (c - p_d), 0)^2                                   [N mm]

with cable stretch ``e_i = len_i(theta) - n g + u_i + e_0`` (motor pull ``u_i``,
pretension stretch ``e_0``), constant point forces ``F_k`` (weights, payload, a
force-controlled rod push), a penalty contact of each disk with an egg-crate foam surface
and one of disk ``d`` with a rigid flat-ended rod (the half-space behind the plane through
``c`` with normal ``n``, the rod's push direction). The gradient uses
``dp_k/dtheta_j = w_j x (p_k - c_j)`` (joint axis ``w_j``, pivot ``c_j``); the Hessian
adds the load stiffness ``w_j x (w_l x (p_k - c_l))`` for ``j <= l``, accumulated with
suffix sums so one evaluation is O(n^2).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from madqn.kernels import fdlibm

N_CABLES = 4
# foam array rows: origin, tangent u, tangent v, outward normal, (amplitude mm, wavelength mm, k_f)
FOAM_ROWS = 5
# rod array rows: (k_r N/mm, disk index, unused), push direction n, plane point c (mm)
ROD_ROWS = 3
# a solve that runs out of Newton iterations continues for RETRY_FACTOR times as many
RETRY_FACTOR = 4


# positions in the ``consts`` array the compiled energy reads (gap, disk thickness, cable
# radius mm; soft-stop stiffness N mm/rad and angle rad; cable stiffness N/mm; pretension
# stretch mm)
GAP, DISK, RADIUS, K_STOP, THETA_STOP, K_CABLE, SLACK = range(7)


@njit(cache=True)
def kinematics(theta, gap, disk, y_na):
    """Points (n+1, 3), pivots (n, 3) and world joint axes (n, 3), mm."""
    n = theta.shape[0]
    pts = np.zeros((n + 1, 3))
    piv = np.zeros((n, 3))
    ax = np.zeros((n, 3))
    R = np.eye(3)
    o = np.zeros(3)
    for j in range(n):
        pitch = j % 2 == 0
        bi = 0 if pitch else 1  # column of the bend direction; rotation is about the other
        for m in range(3):
            ax[j, m] = R[m, 1] if pitch else -R[m, 0]
            piv[j, m] = o[m] + 0.5 * gap * R[m, 2] + y_na[j] * R[m, bi]
        ct, st = fdlibm.cos(theta[j]), fdlibm.sin(theta[j])
        for m in range(3):  # z turns toward the bend direction
            rb, rz = R[m, bi], R[m, 2]
            R[m, bi] = ct * rb - st * rz
            R[m, 2] = st * rb + ct * rz
        for m in range(3):
            o[m] = piv[j, m] + (0.5 * gap + disk) * R[m, 2] - y_na[j] * R[m, bi]
            pts[j + 1, m] = o[m]
    return pts, piv, ax


@njit(cache=True)
def _hole_offset(i, j, r):
    """Offset of cable hole ``i`` (0..3 = motors 1..4) along joint ``j``'s bend direction."""
    if j % 2 == 0:  # pitch joint bends toward +x: motor 2 (+x) and motor 4 (-x)
        return r if i == 1 else (-r if i == 3 else 0.0)
    return r if i == 0 else (-r if i == 2 else 0.0)


@njit(cache=True)
def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@njit(cache=True)
def _dot3(a, b):
    """``a . b`` of two 3-vectors in a fixed order (numba's ``@`` calls the host's BLAS)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def _foam_pen(p, foam):
    """Penetration (mm), its gradient (3,) and Hessian (3, 3) w.r.t. the point ``p``."""
    d = p - foam[0]
    u, v, w = _dot3(d, foam[1]), _dot3(d, foam[2]), _dot3(d, foam[3])
    amp, kap = foam[4, 0], 2.0 * np.pi / foam[4, 1]
    cu, su = fdlibm.cos(kap * u), fdlibm.sin(kap * u)
    cv, sv = fdlibm.cos(kap * v), fdlibm.sin(kap * v)
    pen = amp * cu * cv - w
    grad = -amp * kap * su * cv * foam[1] - amp * kap * cu * sv * foam[2] - foam[3]
    k2 = amp * kap * kap
    hes = (-k2 * cu * cv * (np.outer(foam[1], foam[1]) + np.outer(foam[2], foam[2]))
           + k2 * su * sv * (np.outer(foam[1], foam[2]) + np.outer(foam[2], foam[1])))
    return pen, grad, hes


@njit(cache=True)
def _add_foam_hessian(H, jac, gp, hp, kf, pen):
    """``H += kf (a a^T + pen J hp J^T)`` with ``a = J gp``, sums in a fixed order."""
    n = H.shape[0]
    a = np.zeros(n)
    jh = np.zeros((n, 3))  # J hp
    for j in range(n):
        a[j] = _dot3(jac[j], gp)
        for m in range(3):
            jh[j, m] = jac[j, 0] * hp[0, m] + jac[j, 1] * hp[1, m] + jac[j, 2] * hp[2, m]
    for j in range(n):
        for m in range(n):
            H[j, m] += kf * (a[j] * a[m] + pen * _dot3(jh[j], jac[m]))


@njit(cache=True)
def energy_terms(theta, kj, th0, consts, y_na, u, cscale, F, foam, rod, want_hess):
    """Energy (N mm), gradient (n,), Hessian (n, n) and foam contact force (3,) in N.

    ``consts`` = (gap, disk, r, k_stop, theta_stop, k_c, e_0); ``foam[4, 2] = k_f`` (0: no foam);
    ``rod[0, 0] = k_r`` (0: no rod), see ``ROD_ROWS``.
    """
    n = theta.shape[0]
    gap, disk, r = consts[GAP], consts[DISK], consts[RADIUS]
    kstop, thstop, kc, e0 = consts[K_STOP], consts[THETA_STOP], consts[K_CABLE], consts[SLACK]
    pts, piv, ax = kinematics(theta, gap, disk, y_na)
    E = 0.0
    g = np.zeros(n)
    H = np.zeros((n, n))
    for j in range(n):  # joint springs and soft hard stops
        dth = theta[j] - th0[j]
        E += 0.5 * kj[j] * dth * dth
        g[j] += kj[j] * dth
        H[j, j] += kj[j]
        ex = abs(theta[j]) - thstop
        if ex > 0.0:
            E += 0.5 * kstop * ex * ex
            g[j] += kstop * ex * np.sign(theta[j])
            H[j, j] += kstop
    dl = np.empty(n)
    d2l = np.empty(n)
    for i in range(N_CABLES):  # cables pull only
        length = 0.0
        for j in range(n):
            rho = _hole_offset(i, j, r) - y_na[j]
            ch, sh = fdlibm.cos(0.5 * theta[j]), fdlibm.sin(0.5 * theta[j])
            length += gap * ch - 2.0 * rho * sh
            dl[j] = -0.5 * gap * sh - rho * ch
            d2l[j] = -0.25 * gap * ch + 0.5 * rho * sh
        e = length - n * gap + u[i] + e0
        if e > 0.0:
            k = kc * cscale[i]
            E += 0.5 * k * e * e
            g += k * e * dl
            if want_hess:
                for j in range(n):
                    for m in range(n):
                        H[j, m] += k * dl[j] * dl[m]
                    H[j, j] += k * e * d2l[j]
    Ft = F.copy()  # constant loads plus this configuration's foam forces
    contact = np.zeros(3)
    kf = foam[4, 2]
    for k in range(1, n + 1):
        E -= _dot3(F[k], pts[k])
        if kf > 0.0:
            pen, gp, hp = _foam_pen(pts[k], foam)
            if pen > 0.0:
                E += 0.5 * kf * pen * pen
                Ft[k] -= kf * pen * gp
                contact -= kf * pen * gp
                if want_hess:  # Gauss-Newton and surface-curvature terms
                    jac = np.zeros((n, 3))
                    for j in range(k):
                        jac[j] = _cross(ax[j], pts[k] - piv[j])
                    _add_foam_hessian(H, jac, gp, hp, kf, pen)
    kr = rod[0, 0]
    if kr > 0.0:  # flat rod: pen = n . (c - p_d) is linear in p_d; the Gauss-Newton term
        # here, the curvature of p_d(theta) via the load stiffness of Ft below
        kd = int(rod[0, 1])
        pen = _dot3(rod[1], rod[2] - pts[kd])
        if pen > 0.0:
            E += 0.5 * kr * pen * pen
            Ft[kd] += kr * pen * rod[1]
            if want_hess:
                a = np.zeros(n)
                for j in range(kd):
                    a[j] = _dot3(_cross(ax[j], pts[kd] - piv[j]), rod[1])
                H += kr * np.outer(a, a)
    # loads: g_j = -w_j . sum_{k>j} (p_k - c_j) x F_k ; Hessian via S_l = sum F_k (p_k - c_l)^T
    fsum = np.zeros(3)
    msum = np.zeros(3)
    asum = np.zeros((3, 3))
    S = np.zeros((3, 3))
    for j in range(n - 1, -1, -1):
        p, f, c, w = pts[j + 1], Ft[j + 1], piv[j], ax[j]
        for a in range(3):
            fsum[a] += f[a]
            for b in range(3):
                asum[a, b] += f[a] * p[b]
        msum[0] += p[1] * f[2] - p[2] * f[1]
        msum[1] += p[2] * f[0] - p[0] * f[2]
        msum[2] += p[0] * f[1] - p[1] * f[0]
        g[j] -= (w[0] * (msum[0] - (c[1] * fsum[2] - c[2] * fsum[1]))
                 + w[1] * (msum[1] - (c[2] * fsum[0] - c[0] * fsum[2]))
                 + w[2] * (msum[2] - (c[0] * fsum[1] - c[1] * fsum[0])))
        if want_hess:
            for a in range(3):
                for b in range(3):
                    S[a, b] = asum[a, b] - fsum[a] * c[b]
            tr = S[0, 0] + S[1, 1] + S[2, 2]
            sw0 = S[0, 0] * w[0] + S[1, 0] * w[1] + S[2, 0] * w[2]  # (w_j^T S)
            sw1 = S[0, 1] * w[0] + S[1, 1] * w[1] + S[2, 1] * w[2]
            sw2 = S[0, 2] * w[0] + S[1, 2] * w[1] + S[2, 2] * w[2]
            for i in range(j + 1):
                v = ax[i]
                h = sw0 * v[0] + sw1 * v[1] + sw2 * v[2] - tr * (v[0] * w[0] + v[1] * w[1]
                                                                 + v[2] * w[2])
                H[i, j] -= h
                if i != j:
                    H[j, i] -= h
    return E, g, H, contact


@njit(cache=True)
def _cholesky_solve(H, b):
    """Solve ``H x = b`` for symmetric ``H``; returns (x, ok) with ok False if not PD."""
    n = b.shape[0]
    Lm = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = H[i, j]
            for k in range(j):
                s -= Lm[i, k] * Lm[j, k]
            if i == j:
                if s <= 0.0:
                    return b * 0.0, False
                Lm[i, i] = np.sqrt(s)
            else:
                Lm[i, j] = s / Lm[j, j]
    y = np.empty(n)
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= Lm[i, k] * y[k]
        y[i] = s / Lm[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= Lm[k, i] * x[k]
        x[i] = s / Lm[i, i]
    return x, True


@njit(cache=True)
def newton(theta0, kj, th0, consts, y_na, u, cscale, F, foam, rod, max_iter, gtol, max_step):
    """Minimise the energy from ``theta0``; returns (theta, iterations, converged, contact).

    Newton steps on the analytic Hessian (Levenberg shift if it is not positive
    definite), each joint's step clamped to ``max_step`` rad, backtracking on the
    energy (Armijo), so saddles of the contact energy are left, not converged to.
    """
    th = theta0.copy()
    n = th.shape[0]
    E, g, H, contact = energy_terms(th, kj, th0, consts, y_na, u, cscale, F, foam, rod, True)
    gn = np.max(np.abs(g))
    for it in range(max_iter):
        if gn < gtol:
            return th, it, True, contact
        shift = 0.0
        for _ in range(60):
            Hs = H.copy()
            for j in range(n):
                Hs[j, j] += shift
            d, ok = _cholesky_solve(Hs, g)
            if ok:
                break
            shift = max(4.0 * shift, 1e-3 * np.max(np.abs(np.diag(H))) + 1e-9)
        big = np.max(np.abs(d))
        if big > max_step:
            d *= max_step / big
        slope = 0.0  # > 0: -d is a descent direction of E
        for j in range(n):
            slope += g[j] * d[j]
        t = 1.0
        for _ in range(20):
            tn = th - t * d
            Et, gt, Ht, ct = energy_terms(tn, kj, th0, consts, y_na, u, cscale, F, foam, rod,
                                            True)
            gtn = np.max(np.abs(gt))
            # Armijo on the energy; near the minimum round-off hides the decrease, so a
            # falling gradient with a flat energy is accepted too
            if Et <= E - 1e-4 * t * slope or (gtn < gn and Et <= E + 1e-12 * (1.0 + abs(E))):
                break
            t *= 0.5
        th, E, g, H, gn, contact = tn, Et, gt, Ht, gtn, ct
    return th, max_iter, gn < gtol, contact


def motor_pulls(q_mm: np.ndarray) -> np.ndarray:
    """Pulls (4,) of motors 1..4 in mm: motor 2 pulls q_p (4 releases), motor 1 pulls q_y."""
    return np.array([q_mm[1], q_mm[0], -q_mm[1], -q_mm[0]], dtype=float)


NO_FOAM = np.zeros((FOAM_ROWS, 3))
NO_FOAM[4, 1] = 1.0  # a finite wavelength keeps the unused foam branch well defined
NO_ROD = np.zeros((ROD_ROWS, 3))


class Chain:
    """Newton statics of a cable-driven chain, warm-started from its last solution.

    ``kj`` (n,) joint stiffnesses in N mm/rad; ``y_na`` (n,) pivot offsets along each
    joint's bend direction in mm; ``k_cable_N_per_mm``, ``pretension_N`` per cable.
    """

    def __init__(self, kj: np.ndarray, gap_mm: float, disk_mm: float, r_mm: float,
                 k_cable_N_per_mm: float, pretension_N: float, stop_deg: float = 15.0,
                 k_stop_factor: float = 20.0, y_na_mm: np.ndarray | None = None,
                 max_iter: int = 40, gtol_Nmm: float = 1e-7, max_step_rad: float = 0.1):
        self.kj = np.asarray(kj, dtype=float)
        self.n = self.kj.shape[0]
        if self.n % 2 or self.n < 2:
            raise ValueError(f"need an even number of joints (pitch/yaw pairs), got {self.n}")
        for name, val in (("gap_mm", gap_mm), ("r_mm", r_mm),
                          ("k_cable_N_per_mm", k_cable_N_per_mm)):
            if not (np.isfinite(val) and val > 0):
                raise ValueError(f"{name} must be positive, got {val!r}")
        if not (np.isfinite(pretension_N) and pretension_N >= 0):
            raise ValueError(f"pretension_N must be >= 0, got {pretension_N!r}")
        self.gap_mm, self.disk_mm, self.r_mm = float(gap_mm), float(disk_mm), float(r_mm)
        self.consts = np.array([gap_mm, disk_mm, r_mm, k_stop_factor * float(np.mean(self.kj)),
                             np.deg2rad(stop_deg), k_cable_N_per_mm,
                             pretension_N / k_cable_N_per_mm])
        self.y_na = np.zeros(self.n) if y_na_mm is None else np.asarray(y_na_mm, dtype=float)
        self.max_iter, self.gtol, self.max_step = int(max_iter), float(gtol_Nmm), max_step_rad
        self.theta = np.zeros(self.n)
        self.iterations = 0

    def reset(self) -> None:
        """Forget the warm start (straight chain)."""
        self.theta = np.zeros(self.n)

    def solve(self, motor_mm: np.ndarray, forces_N: np.ndarray, foam: np.ndarray | None = None,
              cable_scale: np.ndarray | None = None, th0: np.ndarray | None = None,
              theta_start: np.ndarray | None = None, kj: np.ndarray | None = None,
              rod: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Equilibrium for motor pulls (4,) mm and point loads (n+1, 3) N.

        ``foam`` (FOAM_ROWS, 3) and ``rod`` (ROD_ROWS, 3) are the packed contacts (None:
        none). Returns (points (n+1, 3) mm, contact force (3,) N of the foam on the chain) and
        keeps the joint angles for the next warm start. ``kj``/``th0`` (n,) override the
        joint springs for this solve (affine branches of a nonlinear material). Newton gets
        ``max_iter`` iterations and, if that is not enough, ``RETRY_FACTOR * max_iter`` more
        from where it stopped; raises RuntimeError if it still does not converge (the
        previous solution is kept).
        """
        start = self.theta if theta_start is None else theta_start
        foam_arr = NO_FOAM if foam is None else foam
        rod_arr = NO_ROD if rod is None else rod
        scale = np.ones(N_CABLES) if cable_scale is None else cable_scale
        rest = np.zeros(self.n) if th0 is None else th0
        springs = self.kj if kj is None else kj
        u = np.asarray(motor_mm, dtype=float)
        theta, its, ok, contact = start, 0, False, np.zeros(3)
        # the joint steps are clamped, so a far warm start or a foam contact's kink can need
        # more than the budget: then continue from where Newton stopped
        for budget in (self.max_iter, RETRY_FACTOR * self.max_iter):
            if ok or not np.all(np.isfinite(theta)):
                break
            theta, used, ok, contact = newton(theta, springs, rest, self.consts, self.y_na, u,
                                              scale, forces_N, foam_arr, rod_arr, budget,
                                              self.gtol, self.max_step)
            its += used
        self.iterations = int(its)
        if not ok or not np.all(np.isfinite(theta)):
            raise RuntimeError(
                f"chain statics did not converge in {self.iterations} Newton iterations "
                f"(motor pulls {np.round(motor_mm, 4).tolist()} mm); state kept")
        self.theta = theta
        pts = kinematics(theta, self.gap_mm, self.disk_mm, self.y_na)[0]
        return pts, contact
