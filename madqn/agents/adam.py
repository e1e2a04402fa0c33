"""Adam over the stacked learners' flat buffer, with the arithmetic of ``torch.optim.Adam``.

:class:`StackedAdam` keeps a step count per learner and a per-learner mask: a learner left
out of an update keeps its weights, moments and step count bit for bit. Its element-wise
work is one compiled pass over the rows: the moments, the IEEE square root (correctly
rounded on every host; aten's ``torch.sqrt`` is MKL's ``vmsSqrt``, whose last bit depends
on the CPU), the step; the roundings of the nine aten operations it replaces, in their
order, without their passes over memory. The bias corrections ``b^t`` are products in
float64 (squaring, no ``pow``), so they too are the same on every host.

Subnormal first moments. A weight whose gradient is exactly 0 (a ReLU unit that never
fires on the batch) has its first moment decay as ``m <- m - (1 - b1) m``. Once ``m`` is
subnormal the rounding stops the decay a few units of the last place above 0
(``M * 0.9`` rounds back to ``M`` for ``M <= 4``), so the moment stays subnormal for as
long as the unit stays dead, and every step multiplies it. x86 cores run a multiply with a
subnormal operand or result through a microcode assist, tens of times slower than a normal
one (flush-to-zero avoids it but gives other bits). At the end of the paper's hardware
training 7-23 % of the hidden layers' moments are subnormal, and the fused step took 4x as
long as with flush-to-zero. For those elements the one-pass step computes the two
roundings from the moment's bits (``decay_units``, ``product_is_zero``): a subnormal
float32 is ``M 2^-149`` with ``0 < M < 2^23``, a result that stays subnormal is
``round_half_even(M c)`` units of ``2^-149``, and ``M c`` is exact in float64. The same
results to the bit, without the assist. (The helpers live in this
file because numba's cache of a kernel only sees the file that defines it.)
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import torch
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

# fma32 is an intrinsic inlined into these kernels: a change to it must touch this file
# too, or numba's cache (which sees only this file) keeps the old code
from madqn.kernels.gemm import fma32

SIGN = np.uint32(0x80000000)
MAGNITUDE = np.uint32(0x7FFFFFFF)
SMALLEST_NORMAL = np.uint32(0x00800000)  # bits of FLT_MIN


@intrinsic
def bits_of(typingctx, x):
    """The bits of float32 ``x`` as uint32 (a bit cast: no float operation touches it)."""
    sig = types.uint32(types.float32)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(32))

    return sig, codegen


@intrinsic
def float_of(typingctx, bits):
    """The float32 whose bits are uint32 ``bits`` (a bit cast)."""
    sig = types.float32(types.uint32)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.FloatType())

    return sig, codegen


@njit(inline="always")
def is_subnormal(bits):
    """Whether float32 ``bits`` (uint32) are a nonzero subnormal."""
    mag = bits & MAGNITUDE
    return mag != 0 and mag < SMALLEST_NORMAL


@njit(inline="always")
def decay_units(bits, keep):
    """Bits of ``m - w m`` rounded once (``fma(w, -m, m)``, aten's ``lerp(m, 0, w)``) for
    a subnormal ``m`` given by ``bits``, ``keep = 1 - w`` (a float64, exact: ``w`` is a
    float32; at most 30 fractional bits, see :func:`_decay_factor`). ``M keep`` is exact in
    float64 (23 + 30 bits), and rounding it to the
    nearest integer, ties to even, is the subnormal result's ``M``; its sign is ``m``'s."""
    mag = np.float64(bits & MAGNITUDE)
    return (bits & SIGN) | np.uint32(np.rint(mag * keep))


@njit(inline="always")
def product_is_zero(bits, c):
    """Whether ``m * c`` rounds to (signed) zero, for a subnormal ``m`` given by ``bits``
    and a float32 ``c`` in (0, 1) given as float64 (``c = 0``: never): ``M c`` (exact in
    float64) at most 1/2 rounds to ``M = 0``, ties to even."""
    return c > 0 and np.float64(bits & MAGNITUDE) * c <= 0.5


@njit(inline="always")
def _moments(gj, mj, vj, w1, b2, c2):
    """``m = lerp(m, g, w1)``, ``v = b2 v + c2 g^2``, as aten computes them."""
    # m_t = m + (1-b1)(g - m) = b1 m + (1-b1) g;  v_t = b2 v + (1-b2) g^2 (w1 = 1-b1, c2 = 1-b2)
    return fma32(w1, gj - mj, mj), fma32(c2 * gj, gj, vj * b2)


@njit(inline="always")
def _den(vj, root, b, eps, v_min):
    """``root / b + eps``, or ``eps`` where ``v < v_min``."""
    return eps if vj < v_min else root / b + eps  # sqrt(v_t) / sqrt(1 - b2^t) + eps


@njit(inline="always")
def _update(pj, mj, vj, root, s, b, eps, v_min):
    """``p - (m s) / (root / b + eps)``, the denominator ``eps`` where ``v < v_min``."""
    return pj - (mj * s) / _den(vj, root, b, eps, v_min)  # p_t = p - (lr/(1-b1^t)) m_t / den


@njit(cache=True, error_model="numpy")  # IEEE division: x/0 is inf or NaN, as in aten
def _adam_fused(p, g, m, v, rows, w1, b2, c2, step_size, bc2_sqrt, eps, v_min, keep):
    """One pass over learner rows ``rows``: the moments, ``sqrt(v_t)`` (IEEE, skipped
    where ``v_t < v_min``: the denominator is then ``eps``) and the step, per element.

    Subnormal moments (module docstring) never reach a float operation: a subnormal ``m``
    with a zero gradient decays through :func:`decay_units` (``keep`` is ``1 - w1`` as a
    float64, exactly; 0 turns this off), and one whose ``m s`` rounds to zero (for
    ``s < 1``) enters the step as that signed zero. Selects, not branches, so the loop
    stays vectorised."""
    for k in rows:
        s, b = step_size[k], bc2_sqrt[k]  # lr / (1 - b1^t), sqrt(1 - b2^t) of learner k
        s64 = np.float64(s) if s < 1 else 0.0  # 0: no zero-product shortcut
        gk, mk, vk, pk = g[k], m[k], v[k], p[k]
        for j in range(g.shape[1]):
            gj, m_bits = gk[j], bits_of(mk[j])
            dead = keep > 0 and gj == 0 and is_subnormal(m_bits)
            # m_t, v_t; a dead unit's m enters as 0 (its v_t is the same: g = 0)
            m_in = float_of(m_bits & SIGN) if dead else mk[j]
            mj, vj = _moments(gj, m_in, vk[j], w1, b2, c2)
            mj = float_of(decay_units(m_bits, keep)) if dead else mj
            mk[j], vk[j] = mj, vj
            root = np.sqrt(np.float32(1.0) if vj < v_min else vj)  # IEEE, correctly rounded
            m_bits = bits_of(mj)
            zero = is_subnormal(m_bits) and product_is_zero(m_bits, s64)
            mj = float_of(m_bits & SIGN) if zero else mj  # m_t s is that signed 0
            pk[j] = _update(pk[j], mj, vj, root, s, b, eps, v_min)  # p - s m / (root/b + eps)


def _decay_factor(beta1: float) -> float:
    """``1 - w1`` for ``w1 = float32(1 - beta1)`` as a float64 where it is exact with at
    most 30 fractional bits (so ``M (1 - w1)`` is exact for every subnormal ``M``), else 0:
    then subnormal moments take the float operations."""
    w1 = float(np.float32(1 - beta1))
    keep = 1.0 - w1
    exact = 0 < w1 < 1 and Fraction(keep) == 1 - Fraction(w1)
    return keep if exact and (Fraction(keep) * 2**30).denominator == 1 else 0.0


def _skip_sqrt_below(beta2: float, eps: float) -> np.float32:
    """The ``v`` under which the square root cannot change Adam's step, or 0.

    Square roots of subnormal floats run about 17 times slower than of normal ones (and a
    long-idle weight's ``v`` decays into them). For ``v`` under the smallest normal float,
    ``sqrt(v) / sqrt(1 - beta2^t) + eps`` rounds to ``eps`` exactly whenever the quotient
    (at most ``sqrt(FLT_MIN) / sqrt(1 - beta2)``, with a margin for the rounding of the
    sqrt and the quotient) is under half a unit in the last place of ``eps``; then the
    fused step takes ``eps`` for those elements (and for ``v = 0``) without their roots
    and gives the same bits.
    """
    tiny = np.finfo(np.float32).tiny
    eps32 = np.float32(eps)
    worst = float(np.sqrt(tiny)) * 1.01 / math.sqrt(max(1.0 - beta2, 0.0)) if beta2 < 1 else np.inf
    return np.float32(tiny) if eps32 > 0 and worst < float(np.spacing(eps32)) / 2 else np.float32(0)


def power_by_squaring(base: float, t: np.ndarray) -> np.ndarray:
    """``base^t`` (float64) for integer ``t >= 0``, by repeated squaring: the products of
    ``base^(2^i)`` over the set bits of ``t``, lowest first, each an IEEE multiply (numpy's
    and libm's ``pow`` pick code by CPU)."""
    e = np.asarray(t, dtype=np.int64).copy()
    out = np.ones(e.shape)
    sq = float(base)
    while e.any():
        out = np.where(e & 1, out * sq, out)
        sq *= sq
        e >>= 1
    return out


def bias_factors(lr: float, betas: tuple[float, float], size: int
                 ) -> tuple[np.ndarray, np.ndarray]:
    """``lr / (1 - b1^t)`` and ``sqrt(1 - b2^t)`` for ``t = 0 .. size - 1``, in float64
    rounded to float32 (``t = 0`` is inf and 0, never read: a stepped learner has t >= 1)."""
    t = np.arange(size)
    with np.errstate(divide="ignore"):
        step = (lr / (1.0 - power_by_squaring(betas[0], t))).astype(np.float32)
    return step, np.sqrt(1.0 - power_by_squaring(betas[1], t)).astype(np.float32)


class StackedAdam:
    """Adam over the flat buffer ``(N * P,)`` of :class:`StackedMLP` (learner-major), with
    a step count and a mask per learner.
    """

    def __init__(self, params: torch.Tensor, n: int, lr: float = 1e-4,
                 betas: tuple[float, float] = (0.9, 0.999), eps: float = 1e-8):
        if not lr > 0:
            raise ValueError(f"lr must be positive, got {lr!r}")
        if n < 1 or params.numel() % n:
            raise ValueError(f"{params.numel()} parameters do not split into {n} learners")
        self.n = int(n)
        self.params = params
        self.lr, self.betas, self.eps = float(lr), (float(betas[0]), float(betas[1])), float(eps)
        self.exp_avg = torch.zeros_like(params)
        self.exp_avg_sq = torch.zeros_like(params)
        self.steps = torch.zeros(n, dtype=torch.int64)
        self._steps = self.steps.numpy()  # shares memory with ``steps``
        self._np = tuple(x.view(n, -1).numpy() for x in (params, self.exp_avg, self.exp_avg_sq))
        self._v_min = _skip_sqrt_below(self.betas[1], self.eps)
        self._step_size = self._bc2_sqrt = np.empty(0, np.float32)
        self._keep = _decay_factor(self.betas[0])

    def _factors(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``lr / (1 - b1^t)`` and ``sqrt(1 - b2^t)`` (float64, rounded to float32) for step
        counts ``t``, from a table grown in blocks (:func:`bias_factors`)."""
        need = int(t.max()) + 1
        if need > len(self._step_size):
            size = -(-need // 4096) * 4096
            self._step_size, self._bc2_sqrt = bias_factors(self.lr, self.betas, size)
        return self._step_size[t], self._bc2_sqrt[t]

    @torch.no_grad()
    def step(self, grad: torch.Tensor, mask: torch.Tensor | np.ndarray | None = None) -> None:
        """One Adam step with ``grad`` ``(N * P,)`` for learners in ``mask`` (bool ``(N,)``).

        Per element, as ``torch.optim.Adam`` (single-tensor): ``m = lerp(m, g, 1 - b1)``,
        ``v = b2 v + (1 - b2) g^2``, ``p -= (lr / bc1) m / (sqrt(v) / sqrt(bc2) + eps)``,
        with the bias corrections in double precision per learner. The products
        ``(1 - b1) (g - m)`` and ``(1 - b2) g g`` are fused multiply-adds, as in aten.
        """
        n = self.n
        mask = np.ones(n, bool) if mask is None else np.asarray(mask, bool)
        if not mask.any():
            return
        self._steps += mask  # t = t + 1 for the stepped learners
        # per learner: step_size = lr / (1 - b1^t), bc2_sqrt = sqrt(1 - b2^t)
        step_size, bc2_sqrt = self._factors(self._steps)
        b1, b2 = self.betas
        p, ea, eas = self._np
        rows = np.flatnonzero(mask)
        f32, g = np.float32, grad.view(n, -1).numpy()
        w1, beta2, c2 = f32(1 - b1), f32(b2), f32(1 - b2)  # lerp weight, b2, 1 - b2
        _adam_fused(p, g, ea, eas, rows, w1, beta2, c2, step_size, bc2_sqrt, f32(self.eps),
                    self._v_min, self._keep)
