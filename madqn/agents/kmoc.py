"""KMOC, the paper's kinematics model-based optimal controller, in its two readings.

Closed loop (``kind="kmoc"``, docs/readings.md item 14): each step, with the tip error
``e`` from the measured tip and the constant-curvature Jacobian ``J_q`` at the current
cable pulls, the cable increment is the bounded damped least-squares step

    dq = argmin_{|dq_i| <= dq_max}  |W^(1/2) (J_q dq - gain e)|^2 + lambda |dq|^2 .

``model="3d"`` (the default): ``e = (x_t - x, y_t - y, z(x_t, y_t) - z)`` with the CC
model's height of the target and the tracker's 3-D tip, ``J_q = d(x, y, z)/dq`` (3x2),
``W = diag(1, 1, z_weight)``; it settles where ``J_q^T W e = 0``, which off the CC surface
(a payload) leaves an (x, y) error. ``model="2d"``: ``e`` and ``J_q`` in (x, y) alone.
``model="feedforward"``: the 2-D step toward ``gain e + (1 - gain) dp_ref`` (resolved
rate with the path's motion ``dp_ref``). The box-constrained quadratic in ``dq`` (2-D) is
solved exactly: the unconstrained minimiser if it is inside the box, otherwise the best
of the edge minimisers (one coordinate at a bound, the other optimal and clipped) and
the corners.

Gain by a stated criterion, not against MADQN: the largest gain in (0, 1] whose step
responses on the CC plant (the model KMOC is designed on, no delay) do not overshoot.
``gain = 1`` (the full model-optimal step, what "optimal" control of the next-step error
means) meets it (tests/test_controllers.py); with one period of actuation delay the error
would obey ``e[k+1] = e[k] - gain e[k-1]`` and need ``gain <= 0.25`` (the delay is an
assumption studied in the robustness map, not the default). ``lambda = 0.1`` mm^2/mm^2 is
small against ``|J_q|^2`` (about 21 near straight), so it barely biases the step but keeps
it finite if the model degrades.

Open loop (``kind="kmoc_open"``): the CC inverse of the target gives the cable pulls, and
the motors move toward them by at most ``dq_max`` per step; the tip is never measured.

Both use the CC model of the robot they drive (``length_mm``, ``r_mm``: the nylon robot's
30 mm and 3.25 mm by default; the nitinol tube's own for the tube).
"""

from __future__ import annotations

import numpy as np

from madqn.agents.base import Controller, seed_list
from madqn.kernels.small import solve2
from madqn.robot import cc
from madqn.task import ACTIONS_MM


def bounded_dls(jac: np.ndarray, target: np.ndarray, lambda_: float, bound: float
                ) -> np.ndarray:
    """Solve ``min |J x - t|^2 + lambda |x|^2`` s.t. ``|x_i| <= bound``, batched.

    jac: ``(S, m, 2)``; target: ``(S, m)`` (m task rows, 2 or 3); returns ``(S, 2)``.
    Every sum runs over the task rows in order and the 2x2 solve is Cramer's rule, all in
    elementwise IEEE arithmetic (``einsum`` and LAPACK pick their kernels by CPU).
    """
    j0, j1, t = jac[..., 0], jac[..., 1], target  # (S, m) columns of J
    h00, h01, h11 = j0[:, 0] * j0[:, 0], j0[:, 0] * j1[:, 0], j1[:, 0] * j1[:, 0]
    g0, g1 = j0[:, 0] * t[:, 0], j1[:, 0] * t[:, 0]  # J^T t
    for r in range(1, jac.shape[1]):
        h00, h01, h11 = h00 + j0[:, r] * j0[:, r], h01 + j0[:, r] * j1[:, r], \
            h11 + j1[:, r] * j1[:, r]
        g0, g1 = g0 + j0[:, r] * t[:, r], g1 + j1[:, r] * t[:, r]
    h00, h11 = h00 + lambda_, h11 + lambda_  # Hessian / 2
    h = np.stack([np.stack([h00, h01], -1), np.stack([h01, h11], -1)], -2)  # (S, 2, 2)
    g = np.stack([g0, g1], -1)

    def cost(x):  # x^T h x - 2 g^T x, term by term
        return (x[:, 0] * (h00 * x[:, 0] + h01 * x[:, 1])
                + x[:, 1] * (h01 * x[:, 0] + h11 * x[:, 1])) - 2.0 * (g0 * x[:, 0]
                                                                     + g1 * x[:, 1])

    cands = [np.stack(solve2(h00, h01, h01, h11, g0, g1), -1)]
    for i in (0, 1):
        j = 1 - i
        for b in (-bound, bound):
            x = np.empty_like(g)
            x[:, i] = b
            x[:, j] = np.clip((g[:, j] - h[:, j, i] * b) / h[:, j, j], -bound, bound)
            cands.append(x)
    cands = np.stack(cands)  # (C, S, 2)
    feasible = np.all(np.abs(cands) <= bound * (1 + 1e-12), axis=-1)
    costs = np.where(feasible, np.stack([cost(c) for c in cands]), np.inf)
    best = np.argmin(costs, axis=0)
    return cands[best, np.arange(g.shape[0])]


MODELS = ("3d", "2d", "feedforward")


class KMOC(Controller):
    """Jacobian closed loop for ``n_seeds`` plants; does not learn or explore.

    model: the task space and step (docs/readings.md item 14): ``"3d"`` (the default) the
    bounded least-squares step on the 3-D tip error with the CC model's 3x2 Jacobian and
    the target's CC height ``z(x, y)``, rows weighted ``(1, 1, z_weight)``; ``"2d"`` the
    same on (x, y) alone; ``"feedforward"`` the resolved-rate step
    ``J^+ (dp_ref + gain e_prev)`` on (x, y), ``dp_ref`` the target's motion since the last
    step and ``e_prev = e - dp_ref`` the error against the previous sample (at gain 1 it
    is the 2-D step).
    lambda_: damping, mm^2/mm^2. gain: fraction of the error corrected per step.
    dq_max_mm: per-cable bound per step (the largest MADQN action, 0.2 mm).
    z_weight: weight of the z row (``"3d"``; 0 is the 2-D step).
    length_mm, r_mm: CC model geometry used for the Jacobian.
    """

    kind = "kmoc"
    discrete = False
    wants_tip = True  # the 3-D step reads the measured tip's z
    robot_params = ("length_mm", "r_mm")  # the model is the driven robot's (the stage's)

    def __init__(self, n_seeds: int = 1, seed: int | list[int] = 0, lambda_: float = 0.1,
                 gain: float = 1.0, dq_max_mm: float = float(np.max(np.abs(ACTIONS_MM))),
                 model: str = "3d", z_weight: float = 1.0,
                 length_mm: float = cc.L_MM, r_mm: float = cc.R_MM):
        if not (lambda_ >= 0 and 0 < gain <= 1 and dq_max_mm > 0 and length_mm > 0
                and r_mm > 0 and z_weight >= 0):
            raise ValueError("KMOC needs lambda_ >= 0, 0 < gain <= 1, z_weight >= 0 and "
                             "positive dq_max_mm, length_mm, r_mm")
        if model not in MODELS:
            raise ValueError(f"unknown KMOC model {model!r}; valid: {', '.join(MODELS)}")
        self.n_seeds = int(n_seeds)
        self.seeds = seed_list(n_seeds, seed)
        self.lambda_, self.gain, self.dq_max_mm = float(lambda_), float(gain), float(dq_max_mm)
        self.model, self.z_weight = model, float(z_weight)
        self.length_mm, self.r_mm = float(length_mm), float(r_mm)
        self._last_target: np.ndarray | None = None  # feedforward: the previous step's

    def act(self, delta_mm, q_mm, explore=True, active=None, target_mm=None, tip_mm=None
            ) -> np.ndarray:
        """Cable increments ``(S, 2)`` in mm for errors ``delta_mm`` at pulls ``q_mm``;
        ``target_mm`` ``(S, 2)`` and the measured ``tip_mm`` ``(S, 3)`` for the 3-D step
        (without them it falls back to the 2-D one), ``target_mm`` for the feed-forward."""
        e = np.asarray(delta_mm, dtype=float).reshape(self.n_seeds, 2)
        q = np.asarray(q_mm, dtype=float).reshape(self.n_seeds, 2)
        geometry = (self.length_mm, self.r_mm)
        if self.model == "3d" and target_mm is not None and tip_mm is not None:
            t = np.asarray(target_mm, dtype=float).reshape(self.n_seeds, 2)
            z_target = cc.tip_mm(cc.inverse(t, *geometry), *geometry)[:, 2]
            tip = np.asarray(tip_mm, dtype=float).reshape(self.n_seeds, 3)
            e3 = np.concatenate([e, (z_target - tip[:, 2])[:, None]], axis=1)
            w = np.sqrt([1.0, 1.0, self.z_weight])
            return bounded_dls(cc.jacobian3(q, *geometry) * w[:, None], self.gain * e3 * w,
                               self.lambda_, self.dq_max_mm)
        goal = self.gain * e
        if self.model == "feedforward" and target_mm is not None:
            t = np.asarray(target_mm, dtype=float).reshape(self.n_seeds, 2)
            if self._last_target is not None:
                # J^+ (dp_ref + gain e_prev): e_prev, the error against the previous sample,
                # is e - dp_ref here (this loop measures e against the current sample)
                goal = goal + (1.0 - self.gain) * (t - self._last_target)
            self._last_target = t.copy()
        return bounded_dls(cc.jacobian(q, *geometry), goal, self.lambda_, self.dq_max_mm)

    def init_kwargs(self) -> dict:
        return {"n_seeds": self.n_seeds, "seed": list(self.seeds), "lambda_": self.lambda_,
                "gain": self.gain, "dq_max_mm": self.dq_max_mm, "model": self.model,
                "z_weight": self.z_weight, "length_mm": self.length_mm, "r_mm": self.r_mm}

    def _rows(self, seeds: np.ndarray) -> dict:
        return {}

    def _set_rows(self, seeds: np.ndarray, rows: dict) -> None:
        pass


class KMOCOpen(KMOC):
    """Open-loop CC inverse: move the cables toward ``cc.inverse(target)``, ``dq_max`` a step.

    Needs the target (``act(..., target_mm=...)``; the control loop passes it); the
    measured tip does not enter the command.
    """

    kind = "kmoc_open"
    wants_tip = False

    def act(self, delta_mm, q_mm, explore=True, active=None, target_mm=None) -> np.ndarray:
        """Cable increments ``(S, 2)`` in mm toward the CC inverse of ``target_mm`` (S, 2)."""
        if target_mm is None:
            raise ValueError("open-loop KMOC needs target_mm: it does not use the tip")
        t = np.asarray(target_mm, dtype=float).reshape(self.n_seeds, 2)
        q = np.asarray(q_mm, dtype=float).reshape(self.n_seeds, 2)
        q_goal = cc.inverse(t, self.length_mm, self.r_mm)
        return np.clip(q_goal - q, -self.dq_max_mm, self.dq_max_mm)
