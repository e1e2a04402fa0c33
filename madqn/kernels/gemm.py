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

Rows of outputs are blocked by four so one weight load serves four outputs, and leftover
rows take the same chain one by one: the blocking changes no output's order. numba compiles
these without fastmath (no contraction, no reassociation); ``llvm.fma`` is the FMA
instruction on x86-64-v3 and a correctly rounded ``fmaf`` call below it, so the bits are
the same at every vector width and on every x86-64 host.
"""

from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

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
    n_in, n_out, rows = x.shape[2], out.shape[2], x.shape[1]
    for n in range(lo, hi):
        w0, b0 = n * per + w_off, n * per + b_off
        bias = flat[b0:b0 + n_out]
        r = 0
        # row views, not one array's rows: LLVM vectorises over j only when it can tell
        # the four rows apart (a runtime check), not four offsets into one array
        while r + ROWS <= rows:
            o0, o1, o2, o3 = out[n, r], out[n, r + 1], out[n, r + 2], out[n, r + 3]
            o0[:] = 0
            o1[:] = 0
            o2[:] = 0
            o3[:] = 0
            for k in range(n_in):
                x0, x1, x2, x3 = x[n, r, k], x[n, r + 1, k], x[n, r + 2, k], x[n, r + 3, k]
                wk = flat[w0 + k * n_out:w0 + (k + 1) * n_out]
                for j in range(n_out):
                    w = wk[j]
                    o0[j] = fma32(x0, w, o0[j])
                    o1[j] = fma32(x1, w, o1[j])
                    o2[j] = fma32(x2, w, o2[j])
                    o3[j] = fma32(x3, w, o3[j])
            r += ROWS
        for rr in range(r, rows):  # leftover rows: the same chain, one row at a time
            o0 = out[n, rr]
            o0[:] = 0
            for k in range(n_in):
                xk, wk = x[n, rr, k], flat[w0 + k * n_out:w0 + (k + 1) * n_out]
                for j in range(n_out):
                    o0[j] = fma32(xk, wk[j], o0[j])
        for rr in range(rows):  # the bias last, as a GEMM adds its C
            o0 = out[n, rr]
            for j in range(n_out):
                o0[j] += bias[j]
        if relu:
            _relu_rows(out, n, 0, rows)


@njit(cache=True)
def grad_params(x, dz, grad, per, w_off, b_off, lo, hi):
    """``dW_n = x[n]^T dz[n]`` and ``db_n = sum_r dz[n, r]`` into ``grad`` ``(N * per,)``.

    x ``(N, B, in)``, dz ``(N, B, out)`` float32, C-contiguous; learners ``lo <= n < hi``.
    """
    n_in, n_out, rows = x.shape[2], dz.shape[2], x.shape[1]
    for n in range(lo, hi):
        w0, b0 = n * per + w_off, n * per + b_off
        k = 0
        while k + ROWS <= n_in:
            g = grad[w0 + k * n_out:w0 + (k + ROWS) * n_out]
            g0, g1, g2, g3 = (g[:n_out], g[n_out:2 * n_out], g[2 * n_out:3 * n_out],
                              g[3 * n_out:])
            g[:] = 0
            for r in range(rows):
                x0, x1, x2, x3 = x[n, r, k], x[n, r, k + 1], x[n, r, k + 2], x[n, r, k + 3]
                d = dz[n, r]
                for j in range(n_out):
                    dj = d[j]
                    g0[j] = fma32(x0, dj, g0[j])
                    g1[j] = fma32(x1, dj, g1[j])
                    g2[j] = fma32(x2, dj, g2[j])
                    g3[j] = fma32(x3, dj, g3[j])
            k += ROWS
        for kk in range(k, n_in):
            g0 = grad[w0 + kk * n_out:w0 + (kk + 1) * n_out]
            g0[:] = 0
            for r in range(rows):
                xk, d = x[n, r, kk], dz[n, r]
                for j in range(n_out):
                    g0[j] = fma32(xk, d[j], g0[j])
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
        r = 0
        while r + ROWS <= rows:
            o0, o1, o2, o3 = d_in[n, r], d_in[n, r + 1], d_in[n, r + 2], d_in[n, r + 3]
            o0[:] = 0
            o1[:] = 0
            o2[:] = 0
            o3[:] = 0
            for j in range(n_out):
                d0, d1, d2, d3 = dz[n, r, j], dz[n, r + 1, j], dz[n, r + 2, j], dz[n, r + 3, j]
                wj = wt[j]
                for k in range(n_in):
                    w = wj[k]
                    o0[k] = fma32(d0, w, o0[k])
                    o1[k] = fma32(d1, w, o1[k])
                    o2[k] = fma32(d2, w, o2[k])
                    o3[k] = fma32(d3, w, o3[k])
            r += ROWS
        for rr in range(r, rows):
            o0 = d_in[n, rr]
            o0[:] = 0
            for j in range(n_out):
                d, wj = dz[n, rr, j], wt[j]
                for k in range(n_in):
                    o0[k] = fma32(d, wj[k], o0[k])
        for rr in range(rows):  # the ReLU's gradient: none where its output was <= 0
            xr, o0 = x[n, rr], d_in[n, rr]
            for k in range(n_in):
                if xr[k] <= 0:
                    o0[k] = 0
