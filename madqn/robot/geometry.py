"""The inextensible chain's pure-geometry reference: uniform joint angles matching the pulls.

Split from madqn.robot.chain (its energy and Newton statics); the tests compare the
chain's statics with this reference at stiff cables.
"""

from __future__ import annotations

import math

import numpy as np

from madqn.kernels.small import solve2


def geometric_angles(q_mm: np.ndarray, n: int, gap_mm: float, r_mm: float) -> np.ndarray:
    """Uniform joint angles (n,) rad of the inextensible chain whose pulled cables match q.

    The reference 'pure geometry' solution: every pitch joint bends ``a``, every yaw
    joint ``b``, and the pulled cable of each pair has exactly its rest length.
    """
    q = np.asarray(q_mm, dtype=float)
    m = n // 2
    s0, s1 = float(np.sign(q[0])), float(np.sign(q[1]))
    a, b = float(q[0]) / (m * r_mm), float(q[1]) / (m * r_mm)  # small-bend guess
    for _ in range(50):  # Newton in scalars (math's libm, a 2x2 solve of one's own)
        ca, sa, cb, sb = math.cos(a / 2), math.sin(a / 2), math.cos(b / 2), math.sin(b / 2)
        # shortening of the pulled cables (+x side for q_p > 0, +y for q_y > 0); an axis
        # with no pull stays straight by symmetry
        fa = m * (gap_mm - gap_mm * ca + 2 * s0 * r_mm * sa) + m * (gap_mm - gap_mm * cb) \
            - abs(float(q[0]))
        fb = m * (gap_mm - gap_mm * cb + 2 * s1 * r_mm * sb) + m * (gap_mm - gap_mm * ca) \
            - abs(float(q[1]))
        ga, gb = 0.5 * gap_mm * sa, 0.5 * gap_mm * sb
        jac = [[m * (ga + s0 * r_mm * ca), m * gb], [m * ga, m * (gb + s1 * r_mm * cb)]]
        if s0 == 0.0:
            jac[0], fa = [1.0, 0.0], a
        if s1 == 0.0:
            jac[1], fb = [0.0, 1.0], b
        da, db = solve2(jac[0][0], jac[0][1], jac[1][0], jac[1][1], fa, fb)
        a, b = a - da, b - db
        if max(abs(da), abs(db)) < 1e-14:
            break
    ab = (a, b)
    theta = np.empty(n)
    theta[0::2], theta[1::2] = ab[0], ab[1]
    return theta
