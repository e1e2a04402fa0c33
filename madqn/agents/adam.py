"""Adam over the stacked learners' flat buffer, with the arithmetic of ``torch.optim.Adam``.

:class:`StackedAdam` keeps a step count per learner and a per-learner mask: a learner left
out of an update keeps its weights, moments and step count bit for bit. Its element-wise
work is one compiled pass per chunk of a row (moments, MKL's square root called as aten
calls it, the step) where this torch's ``torch.sqrt`` is MKL's ``vmsSqrt``, else two
compiled passes around ``torch.sqrt``: either way the same roundings, in the same order, as
the nine aten operations it replaces, without their passes over memory or MKL's slow
roots of 0.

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

import ctypes
import functools
import os
import sys
from fractions import Fraction

import numpy as np
import torch
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from madqn.agents.qnet import row_runs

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


@intrinsic
def _fma32(typingctx, a, b, c):
    """``a * b + c`` rounded once (LLVM's ``fma.f32``): aten's vectorised lerp and addcmul
    fuse these products, so the fused Adam must too to give the same bits."""
    sig = types.float32(types.float32, types.float32, types.float32)

    def codegen(context, builder, signature, args):
        f32 = ir.FloatType()
        fn = builder.module.declare_intrinsic("llvm.fma", [f32], ir.FunctionType(f32, [f32] * 3))
        return builder.call(fn, args)

    return sig, codegen


@njit(inline="always")
def _moments(gj, mj, vj, w1, b2, c2):
    """``m = lerp(m, g, w1)``, ``v = b2 v + c2 g^2``, as aten computes them."""
    # m_t = m + (1-b1)(g - m) = b1 m + (1-b1) g;  v_t = b2 v + (1-b2) g^2 (w1 = 1-b1, c2 = 1-b2)
    return _fma32(w1, gj - mj, mj), _fma32(c2 * gj, gj, vj * b2)


@njit(inline="always")
def _den(vj, root, b, eps, v_min):
    """``root / b + eps``, or ``eps`` where ``v < v_min``."""
    return eps if vj < v_min else root / b + eps  # sqrt(v_t) / sqrt(1 - b2^t) + eps


@njit(inline="always")
def _update(pj, mj, vj, root, s, b, eps, v_min):
    """``p - (m s) / (root / b + eps)``, the denominator ``eps`` where ``v < v_min``."""
    return pj - (mj * s) / _den(vj, root, b, eps, v_min)  # p_t = p - (lr/(1-b1^t)) m_t / den


@njit(cache=True, error_model="numpy")  # IEEE division: x/0 is inf or NaN, as in aten
def _adam_moments(g, m, v, rows, w1, b2, c2, v_min, sqrt_in):
    """Pass 1 over learner rows ``rows``: the moments, and ``sqrt_in = v``, or 1 where
    ``v < v_min`` (pass 2 does not read those roots: MKL's square root of 0 or of a
    subnormal is ten times slower)."""
    for k in rows:
        for j in range(g.shape[1]):
            m[k, j], vj = _moments(g[k, j], m[k, j], v[k, j], w1, b2, c2)
            v[k, j] = vj
            sqrt_in[k, j] = np.float32(1.0) if vj < v_min else vj  # the root's input: v_t


@njit(cache=True, error_model="numpy")
def _adam_apply(p, m, v, sqrt_v, rows, step_size, bc2_sqrt, eps, v_min):
    """Pass 2: ``p -= (m step_size) / (sqrt_v / bc2_sqrt + eps)`` with per-learner factors;
    the denominator is ``eps`` where ``v < v_min`` (what the root would round to)."""
    for k in rows:
        s, b = step_size[k], bc2_sqrt[k]
        for j in range(p.shape[1]):
            # p_t = p - s m_t / (sqrt(v_t) / b + eps)
            p[k, j] = _update(p[k, j], m[k, j], v[k, j], sqrt_v[k, j], s, b, eps, v_min)


# aten's mode for MKL's vector square root (aten/src/ATen/cpu/vml.h):
# VML_HA | VML_FTZDAZ_OFF | VML_ERRMODE_IGNORE
_VML_MODE = np.int64(0x2 | 0x140000 | 0x100)
# elements of a row per root call in the one-pass step: its six 16 KB slices stay in the
# L2 cache between the passes (1.3-1.6x the three passes' rate here; 2048 is as fast)
SQRT_CHUNK = 4096


@functools.cache  # one library lookup and check per process, not per optimiser
def _vml_sqrt_address() -> int:
    """Address of MKL's ``vmsSqrt`` (the kernel of ``torch.sqrt`` on float32 here), or 0
    where this torch has none or its ``torch.sqrt`` gives other bits (a check on floats
    where MKL's and the IEEE root differ): then the fused step falls back to the passes."""
    name = {"darwin": "libtorch_cpu.dylib", "win32": "torch_cpu.dll"}.get(
        sys.platform, "libtorch_cpu.so")
    try:
        fn = ctypes.CDLL(os.path.join(os.path.dirname(torch.__file__), "lib", name)).vmsSqrt
    except (OSError, AttributeError):
        return 0
    fn.restype = None
    fn.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int64]
    x = np.linspace(1.0, 4.0, 4099, dtype=np.float32)
    mine = np.empty_like(x)
    fn(x.size, x.ctypes.data, mine.ctypes.data, int(_VML_MODE))
    same = np.array_equal(mine.view(np.uint32),
                          torch.sqrt(torch.from_numpy(x)).numpy().view(np.uint32))
    return int(ctypes.cast(fn, ctypes.c_void_p).value or 0) if same else 0


@intrinsic
def _call_vml(typingctx, fn, n, src, dst, mode):
    """``fn(n, src, dst, mode)`` for the address ``fn`` of ``vmsSqrt`` (float pointers)."""
    sig = types.void(fn, n, src, dst, mode)

    def codegen(context, builder, signature, args):
        fn, n, src, dst, mode = args
        f32p = ir.PointerType(ir.FloatType())
        fnty = ir.FunctionType(ir.VoidType(), [ir.IntType(32), f32p, f32p, ir.IntType(64)])
        builder.call(builder.inttoptr(fn, fnty.as_pointer()),
                     [builder.trunc(n, ir.IntType(32)), builder.inttoptr(src, f32p),
                      builder.inttoptr(dst, f32p), mode])
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True, error_model="numpy")
def _adam_fused(p, g, m, v, rows, w1, b2, c2, step_size, bc2_sqrt, eps, v_min, sqrt_fn,
                chunk_in, chunk_out, keep):
    """Pass 1, MKL's root and pass 2 chunk by chunk of ``chunk_in.size`` elements, which
    stay in the L2 cache between them (``SQRT_CHUNK``): the same operations on each element as
    :func:`_adam_moments`, ``torch.sqrt`` and :func:`_adam_apply`, with half their
    traffic to memory.

    Subnormal moments (module docstring) never reach a float operation: in pass 1 a
    subnormal ``m`` with a zero gradient decays through :func:`decay_units` (``keep`` is
    ``1 - w1`` as a float64, exactly; 0 turns this off), in pass 2 one whose ``m s``
    rounds to zero (for ``s < 1``) enters the step as that signed zero. Selects, not
    branches, so the loops stay vectorised."""
    c, width = chunk_in.size, g.shape[1]
    src, dst = chunk_in.ctypes.data, chunk_out.ctypes.data
    for k in rows:
        s, b = step_size[k], bc2_sqrt[k]  # lr / (1 - b1^t), sqrt(1 - b2^t) of learner k
        s64 = np.float64(s) if s < 1 else 0.0  # 0: no zero-product shortcut
        gk, mk, vk, pk = g[k], m[k], v[k], p[k]
        for lo in range(0, width, c):
            n = min(c, width - lo)
            gc, mc, vc, pc = gk[lo:lo + n], mk[lo:lo + n], vk[lo:lo + n], pk[lo:lo + n]
            for j in range(n):
                gj, m_bits = gc[j], bits_of(mc[j])
                dead = keep > 0 and gj == 0 and is_subnormal(m_bits)
                # m_t, v_t; a dead unit's m enters as 0 (its v_t is the same: g = 0)
                m_in = float_of(m_bits & SIGN) if dead else mc[j]
                mj, vj = _moments(gj, m_in, vc[j], w1, b2, c2)
                mc[j] = float_of(decay_units(m_bits, keep)) if dead else mj
                vc[j] = vj
                chunk_in[j] = np.float32(1.0) if vj < v_min else vj
            _call_vml(sqrt_fn, n, src, dst, _VML_MODE)  # chunk_out = sqrt(v_t)
            for j in range(n):  # p_t = p - s m_t / (sqrt(v_t) / b + eps)
                m_bits = bits_of(mc[j])
                zero = is_subnormal(m_bits) and product_is_zero(m_bits, s64)
                mj = float_of(m_bits & SIGN) if zero else mc[j]  # m_t s is that signed 0
                pc[j] = _update(pc[j], mj, vc[j], chunk_out[j], s, b, eps, v_min)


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
    fused step takes ``eps`` for those elements (and for ``v = 0``, whose root MKL also
    computes slowly) without their roots and gives the same bits.
    """
    tiny = np.finfo(np.float32).tiny
    eps32 = np.float32(eps)
    worst = float(np.sqrt(tiny)) * 1.01 / max(1.0 - beta2, 0.0) ** 0.5 if beta2 < 1 else np.inf
    return np.float32(tiny) if eps32 > 0 and worst < float(np.spacing(eps32)) / 2 else np.float32(0)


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
        self._sqrt_fn = _vml_sqrt_address()
        # the root's buffer: a chunk of a row for the fused step, else every row
        self._sqrt_v = (torch.empty(2, SQRT_CHUNK) if self._sqrt_fn
                        else torch.empty_like(params).view(n, -1))
        self._np = tuple(x.view(n, -1).numpy() for x in (params, self.exp_avg, self.exp_avg_sq))
        self._v_min = _skip_sqrt_below(self.betas[1], self.eps)
        self._step_size = self._bc2_sqrt = np.empty(0, np.float32)
        self._keep = _decay_factor(self.betas[0])

    def _factors(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``lr / (1 - b1^t)`` and ``sqrt(1 - b2^t)`` (float64, rounded to float32) for step
        counts ``t``, from a table grown in blocks: the same aten operations on a longer
        vector give the same bits (``tests/test_qnet.py`` compares them count by count)
        without the per-call cost of six small tensor operations."""
        need = int(t.max()) + 1
        if need > len(self._step_size):
            size = -(-need // 4096) * 4096
            tt = torch.arange(size, dtype=torch.float64)
            b1, b2 = self.betas
            self._step_size = (self.lr / (1.0 - b1**tt)).to(torch.float32).numpy()
            self._bc2_sqrt = torch.sqrt(1.0 - b2**tt).to(torch.float32).numpy()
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
        if self._sqrt_fn:
            chunk_in, chunk_out = self._sqrt_v.numpy()
            _adam_fused(p, g, ea, eas, rows, w1, beta2, c2, step_size, bc2_sqrt, f32(self.eps),
                        self._v_min, self._sqrt_fn, chunk_in, chunk_out, self._keep)
            return
        sqrt_v = self._sqrt_v.numpy()
        # m_t = b1 m + (1-b1) g, v_t = b2 v + (1-b2) g^2; sqrt_v = v_t
        _adam_moments(g, ea, eas, rows, w1, beta2, c2, self._v_min, sqrt_v)
        for lo, hi in row_runs(mask):  # aten's sqrt (MKL's, not IEEE-rounded): keep its bits
            torch.sqrt(self._sqrt_v[lo:hi], out=self._sqrt_v[lo:hi])
        # p_t = p - step_size m_t / (sqrt(v_t) / bc2_sqrt + eps)
        _adam_apply(p, ea, eas, sqrt_v, rows, step_size, bc2_sqrt, f32(self.eps), self._v_min)
