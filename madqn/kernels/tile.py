"""Register-tiled fma chains: an ``MR x NR`` tile of outputs held in vector registers.

:func:`chains` computes ``o[r, j] = chain over k of fma(x[r, k], w[k, j], .)`` from +0,
``k = 0, 1, ...`` in index order, exactly as :func:`madqn.kernels.gemm.chains_by_rows`
does, but keeps ``MR`` rows x ``NV`` vectors of outputs in registers while ``k`` runs
(BLIS's micro-kernel): each step broadcasts ``x[r, k]``, loads one row of ``w`` per
vector and applies one ``llvm.fma`` per output. Every output is still one chain in
``k`` order; only where it lives between steps changes, so the bits are those of the
row kernel on every host and at every vector width (a lane's ``llvm.fma.v16f32`` is the
scalar ``fmaf``). Row and column edges take smaller tiles of the same chain, and the
last ``< V`` columns the row kernel.

The tile is chosen at import by the host's vector width (``V`` = 16 with AVX-512, else
8): ``MR x NV`` accumulators fill most of the 32 (AVX-512) or 16 (AVX2) vector
registers. The choice moves only speed.
"""

from __future__ import annotations

import llvmlite.binding as llvm
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

V = 16 if llvm.get_host_cpu_features().get("avx512f", False) else 8  # float32 lanes
MR = 8 if V == 16 else 6  # rows of outputs per tile
NV = 2  # vectors of outputs per tile row (NR = NV * V columns)


def make_tile(mr: int, nv: int, masked: bool = False, V: int = V):  # noqa: N803
    """An intrinsic ``tile(o, x, w, ldo, ldx, ldw, k1, nc)`` over raw float32 addresses:
    ``o[r, c] = chain over 0 <= k < k1 of fma(x[r, k], w[k, c], .)`` from +0 for
    ``r < mr``, ``c < nv * V`` (``c < nc <= V`` if ``masked``: masked loads and stores,
    the other lanes neither read nor written); leading dimensions in elements. ``V``: lanes
    per vector (the host's by default; another width gives the same bits, slower)."""

    @intrinsic
    def tile(typingctx, o_p, x_p, w_p, ldo, ldx, ldw, k1, nc):
        sig = types.void(*[types.intp] * 8)

        def codegen(context, builder, signature, args):
            o_i, x_i, w_i, ldo_, ldx_, ldw_, k1_, nc_ = args
            f32, i64, i32 = ir.FloatType(), ir.IntType(64), ir.IntType(32)
            vt = ir.VectorType(f32, V)
            name = f"llvm.fma.v{V}f32"  # llvmlite's declare_intrinsic names scalars only
            fma = builder.module.globals.get(name) or ir.Function(
                builder.module, ir.FunctionType(vt, [vt] * 3), name)
            o = builder.inttoptr(o_i, f32.as_pointer())
            x = builder.inttoptr(x_i, f32.as_pointer())
            w = builder.inttoptr(w_i, f32.as_pointer())
            zero = ir.Constant(vt, None)
            splat = ir.Constant(ir.VectorType(i32, V), [0] * V)
            if masked:
                lanes = ir.Constant(ir.VectorType(i64, V), list(range(V)))
                ncv = builder.shuffle_vector(builder.insert_element(
                    ir.Constant(ir.VectorType(i64, V), ir.Undefined), nc_, ir.Constant(i32, 0)),
                    ir.Constant(ir.VectorType(i64, V), ir.Undefined), splat)
                mask = builder.icmp_unsigned("<", lanes, ncv)
                mty = ir.VectorType(ir.IntType(1), V)
                ptr = ir.PointerType()
                mload = builder.module.globals.get(f"llvm.masked.load.v{V}f32.p0") or ir.Function(
                    builder.module, ir.FunctionType(vt, [ptr, i32, mty, vt]),
                    f"llvm.masked.load.v{V}f32.p0")
                mstore = builder.module.globals.get(f"llvm.masked.store.v{V}f32.p0") or \
                    ir.Function(builder.module, ir.FunctionType(ir.VoidType(), [vt, ptr, i32, mty]),
                                f"llvm.masked.store.v{V}f32.p0")
                align4 = ir.Constant(i32, 4)
            pre = builder.block
            loop = builder.append_basic_block("tile.k")
            done = builder.append_basic_block("tile.done")
            builder.cbranch(builder.icmp_signed(">", k1_, ir.Constant(i64, 0)), loop, done)
            builder.position_at_end(loop)
            k = builder.phi(i64)
            k.add_incoming(ir.Constant(i64, 0), pre)
            acc = [[builder.phi(vt) for _ in range(nv)] for _ in range(mr)]
            wrow = builder.gep(w, [builder.mul(k, ldw_)])
            if masked:
                wv = [builder.call(mload, [builder.bitcast(wrow, ptr), align4, mask, zero])]
            else:
                wv = [builder.load(builder.bitcast(builder.gep(wrow, [ir.Constant(i64, c * V)]),
                                                   vt.as_pointer()), align=4) for c in range(nv)]
            new = []
            for r in range(mr):
                xs = builder.load(builder.gep(x, [builder.add(
                    builder.mul(ir.Constant(i64, r), ldx_), k)]))
                xb = builder.shuffle_vector(builder.insert_element(
                    ir.Constant(vt, ir.Undefined), xs, ir.Constant(i32, 0)),
                    ir.Constant(vt, ir.Undefined), splat)
                new.append([builder.call(fma, [xb, wv[c], acc[r][c]]) for c in range(nv)])
            k_next = builder.add(k, ir.Constant(i64, 1))
            tail = builder.block
            k.add_incoming(k_next, tail)
            for r in range(mr):
                for c in range(nv):
                    acc[r][c].add_incoming(zero, pre)
                    acc[r][c].add_incoming(new[r][c], tail)
            builder.cbranch(builder.icmp_signed("<", k_next, k1_), loop, done)
            builder.position_at_end(done)
            res = [[builder.phi(vt) for _ in range(nv)] for _ in range(mr)]  # phis first
            for r in range(mr):
                orow = builder.gep(o, [builder.mul(ir.Constant(i64, r), ldo_)])
                for c in range(nv):
                    res[r][c].add_incoming(zero, pre)
                    res[r][c].add_incoming(new[r][c], tail)
                    dst = builder.gep(orow, [ir.Constant(i64, c * V)])
                    if masked:
                        builder.call(mstore, [res[r][c], builder.bitcast(dst, ptr), align4, mask])
                    else:
                        builder.store(res[r][c], builder.bitcast(dst, vt.as_pointer()), align=4)
            return context.get_dummy_value()

        return sig, codegen

    return tile


_full = make_tile(MR, NV)  # the main tile
_row = make_tile(1, NV)  # leftover rows
_col = make_tile(MR, 1)  # leftover full vectors of columns
_one = make_tile(1, 1)  # leftover rows x leftover vectors
_col_m = make_tile(MR, 1, True)  # the last < V columns
_one_m = make_tile(1, 1, True)


@njit(cache=True)
def chains(o, x, w):
    """``o[r, j] = chain over k of fma(x[r, k], w[k, j], .)`` from +0, for every output:
    o ``(R, J)``, x ``(R, K)``, w ``(K, J)`` float32, rows contiguous (unit inner stride).

    Returns the number of leading columns done (a multiple of ``V``); the caller runs the
    rest with the row kernel, the same chain.
    """
    rows, n_red, n_out = x.shape[0], x.shape[1], o.shape[1]
    ldo, ldx, ldw = o.strides[0] // 4, x.strides[0] // 4, w.strides[0] // 4
    op, xp, wp = o.ctypes.data, x.ctypes.data, w.ctypes.data
    nr = NV * V
    j = 0
    while j + nr <= n_out:
        r = 0
        while r + MR <= rows:
            _full(op + 4 * (r * ldo + j), xp + 4 * r * ldx, wp + 4 * j, ldo, ldx, ldw, n_red, V)
            r += MR
        while r < rows:
            _row(op + 4 * (r * ldo + j), xp + 4 * r * ldx, wp + 4 * j, ldo, ldx, ldw, n_red, V)
            r += 1
        j += nr
    while j + V <= n_out:
        r = 0
        while r + MR <= rows:
            _col(op + 4 * (r * ldo + j), xp + 4 * r * ldx, wp + 4 * j, ldo, ldx, ldw, n_red, V)
            r += MR
        while r < rows:
            _one(op + 4 * (r * ldo + j), xp + 4 * r * ldx, wp + 4 * j, ldo, ldx, ldw, n_red, V)
            r += 1
        j += V
    if j < n_out:
        r = 0
        while r + MR <= rows:
            _col_m(op + 4 * (r * ldo + j), xp + 4 * r * ldx, wp + 4 * j, ldo, ldx, ldw, n_red,
                   n_out - j)
            r += MR
        while r < rows:
            _one_m(op + 4 * (r * ldo + j), xp + 4 * r * ldx, wp + 4 * j, ldo, ldx, ldw, n_red,
                   n_out - j)
            r += 1
    return n_out
