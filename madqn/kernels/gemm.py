"""The learners' products in a fixed order: every output one chain of fused multiply-adds.

A stacked layer holds ``N`` learners' weights ``W`` ``(in, out)`` and biases ``(out,)`` in
one flat float32 buffer (:class:`madqn.agents.qnet.StackedMLP`: learner ``n``'s slice at
``n * P``, a layer's weights at offset ``w_off``, row ``k`` of ``W`` at ``w_off + k out``).
Each kernel's vector lanes run over outputs; each output's reduction runs in index order
through :func:`fma32`, one rounding per step:

* forward, ``z[r, j] = sum_k x[r, k] W[k, j] + b[j]``: start at 0, ``k = 0, 1, ...``,
  then one add of ``b[j]`` (a GEMM's ``acc + C``; ReLU applied after, where asked);
* weight gradient, ``dW[k, j] = sum_r x[r, k] dz[r, j]``: start at 0, ``r = 0, 1, ...``;
  bias gradient ``db[j] = sum_r dz[r, j]`` by plain adds in the same order;
* input gradient, ``dx[r, k] = sum_j dz[r, j] W[k, j]``: start at 0, ``j = 0, 1, ...``,
  then zero where the layer's input ``x[r, k] <= 0`` (aten's ``threshold_backward``).

Register tiles (:mod:`madqn.kernels.tile`): an ``MR x NR`` tile of outputs stays in vector
registers while the reduction runs over ``k`` in index order (BLIS's micro-kernel), the
tile chosen at import by the host's vector width; edges take smaller and masked tiles.
:func:`chains_by_rows`, four rows at a time and four steps per pass, is the kernel before
tiling, kept as the tiles' bit-for-bit reference. Neither changes any output's order.
numba compiles these without fastmath (no contraction, no reassociation); ``llvm.fma`` is
the FMA instruction on x86-64-v3 and a correctly rounded ``fmaf`` call below it, so the
bits are the same at every vector width and on every x86-64 host.
"""

from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from madqn.kernels import tile

ROWS = 4  # output rows per block


@intrinsic
def fma32(typingctx, a, b, c):
    """``a * b + c`` rounded once in float32 (LLVM's ``llvm.fma.f32``)."""
    sig = types.float32(types.float32, types.float32, types.float32)

    def codegen(context, builder, signature, args):
        f32 = ir.FloatType()
        fn = builder.module.declare_intrinsic("llvm.fma", [f32], ir.FunctionType(f32, [f32] * 3))
        return builder.call(fn, args)

    return sig, codegen


@njit(cache=True)
def _fma_rows(o, xr, w, k0, k1, n_out):
    """``o[j] = chain over k0 <= k < k1 of fma(xr[k], w[k], .)`` for one output row ``o``;
    ``w[k]`` is row k of the weights (a view), four steps per pass."""
    k = k0
    while k + 4 <= k1:
        wa, wb, wc, wd = w[k], w[k + 1], w[k + 2], w[k + 3]
        a0, a1, a2, a3 = xr[k], xr[k + 1], xr[k + 2], xr[k + 3]
        for j in range(n_out):
            o[j] = fma32(a3, wd[j], fma32(a2, wc[j], fma32(a1, wb[j], fma32(a0, wa[j], o[j]))))
        k += 4
    while k < k1:
        wa, a0 = w[k], xr[k]
        for j in range(n_out):
            o[j] = fma32(a0, wa[j], o[j])
        k += 1


@njit(cache=True)
def _fma_block(o0, o1, o2, o3, xa, xb, xc, xd, w, k1, n_out):
    """Four output rows at once, the chain over ``0 <= k < k1`` (see :func:`_fma_rows`)."""
    k = 0
    while k + 4 <= k1:
        wa, wb, wc, wd = w[k], w[k + 1], w[k + 2], w[k + 3]
        a0, a1, a2, a3 = xa[k], xa[k + 1], xa[k + 2], xa[k + 3]
        b0, b1, b2, b3 = xb[k], xb[k + 1], xb[k + 2], xb[k + 3]
        c0, c1, c2, c3 = xc[k], xc[k + 1], xc[k + 2], xc[k + 3]
        d0, d1, d2, d3 = xd[k], xd[k + 1], xd[k + 2], xd[k + 3]
        for j in range(n_out):
            p, q, s, t = wa[j], wb[j], wc[j], wd[j]
            o0[j] = fma32(a3, t, fma32(a2, s, fma32(a1, q, fma32(a0, p, o0[j]))))
            o1[j] = fma32(b3, t, fma32(b2, s, fma32(b1, q, fma32(b0, p, o1[j]))))
            o2[j] = fma32(c3, t, fma32(c2, s, fma32(c1, q, fma32(c0, p, o2[j]))))
            o3[j] = fma32(d3, t, fma32(d2, s, fma32(d1, q, fma32(d0, p, o3[j]))))
        k += 4
    while k < k1:
        wa, a0, b0, c0, d0 = w[k], xa[k], xb[k], xc[k], xd[k]
        for j in range(n_out):
            p = wa[j]
            o0[j] = fma32(a0, p, o0[j])
            o1[j] = fma32(b0, p, o1[j])
            o2[j] = fma32(c0, p, o2[j])
            o3[j] = fma32(d0, p, o3[j])
        k += 1


@njit(cache=True)
def chains_by_rows(o, x, w):
    """``o[r, j] = chain over k of fma(x[r, k], w[k, j], .)`` from 0, for every row ``r``:
    o ``(R, J)``, x ``(R, K)``, w ``(K, J)`` float32 (views; rows contiguous). Four rows
    at a time; the edge of :func:`_chains` and its bit-for-bit reference."""
    rows, n_red, n_out = x.shape[0], x.shape[1], o.shape[1]
    o[:] = 0
    r = 0
    # row views, not one array's rows: LLVM vectorises over j only when it can tell the
    # rows apart (a runtime check), not offsets into one array
    while r + ROWS <= rows:
        _fma_block(o[r], o[r + 1], o[r + 2], o[r + 3], x[r], x[r + 1], x[r + 2], x[r + 3],
                   w, n_red, n_out)
        r += ROWS
    for rr in range(r, rows):  # leftover rows: the same chain, one row at a time
        _fma_rows(o[rr], x[rr], w, 0, n_red, n_out)


@njit(cache=True)
def _chains(o, x, w):
    """:func:`chains_by_rows`'s outputs, bit for bit, by register tiles
    (:func:`madqn.kernels.tile.chains`); the last ``< V`` columns by rows."""
    j = tile.chains(o, x, w)
    if j < o.shape[1]:
        chains_by_rows(o[:, j:], x, w[:, j:])


@njit(cache=True)
def _relu_rows(out, n, r0, r1):
    for r in range(r0, r1):
        for j in range(out.shape[2]):
            if out[n, r, j] < 0:  # -0.0 and NaN pass, as max(x, 0) lets NaN through
                out[n, r, j] = 0


@njit(cache=True)
def forward(flat, per, w_off, b_off, x, out, lo, hi, relu):
    """``out[n] = x[n] W_n + b_n`` (then ReLU if ``relu``) for learners ``lo <= n < hi``.

    flat: ``(N * per,)`` float32 parameters; x ``(N, B, in)``, out ``(N, B, out)`` float32,
    C-contiguous.
    """
    n_in, n_out = x.shape[2], out.shape[2]
    for n in range(lo, hi):
        w0, b0 = n * per + w_off, n * per + b_off
        w = flat[w0:w0 + n_in * n_out].reshape(n_in, n_out)
        _chains(out[n], x[n], w)
        bias = flat[b0:b0 + n_out]
        for r in range(x.shape[1]):  # the bias last, as a GEMM adds its C
            o = out[n, r]
            for j in range(n_out):
                o[j] += bias[j]
        if relu:
            _relu_rows(out, n, 0, x.shape[1])


@njit(cache=True)
def grad_params(x, dz, grad, per, w_off, b_off, lo, hi, xt):
    """``dW_n = x[n]^T dz[n]`` and ``db_n = sum_r dz[n, r]`` into ``grad`` ``(N * per,)``.

    x ``(N, B, in)``, dz ``(N, B, out)`` float32, C-contiguous; learners ``lo <= n < hi``;
    xt ``(in, B)`` float32 scratch (``x[n]`` transposed: the chains over the batch read
    rows of it).
    """
    n_in, n_out, rows = x.shape[2], dz.shape[2], x.shape[1]
    for n in range(lo, hi):
        w0, b0 = n * per + w_off, n * per + b_off
        for r in range(rows):
            for k in range(n_in):
                xt[k, r] = x[n, r, k]
        _chains(grad[w0:w0 + n_in * n_out].reshape(n_in, n_out), xt, dz[n])
        gb = grad[b0:b0 + n_out]
        gb[:] = 0
        for r in range(rows):
            d = dz[n, r]
            for j in range(n_out):
                gb[j] += d[j]


@njit(cache=True)
def grad_input(dz, flat, per, w_off, x, d_in, wt, lo, hi):
    """``d_in[n] = (dz[n] W_n^T) * 1[x[n] > 0]`` for learners ``lo <= n < hi``.

    dz ``(N, B, out)``, x and d_in ``(N, B, in)`` float32, C-contiguous; wt ``(out, in)``
    float32 scratch (``W_n`` transposed, so the lanes over ``k`` read contiguous memory).
    """
    n_in, n_out, rows = x.shape[2], dz.shape[2], x.shape[1]
    for n in range(lo, hi):
        w0 = n * per + w_off
        for k in range(n_in):
            for j in range(n_out):
                wt[j, k] = flat[w0 + k * n_out + j]
        _chains(d_in[n], dz[n], wt)
        for rr in range(rows):  # the ReLU's gradient: none where its output was <= 0
            xr, o0 = x[n, rr], d_in[n, rr]
            for k in range(n_in):
                if xr[k] <= 0:
                    o0[k] = 0
