"""The learner's products, before and after register tiling, against MKL and the FMA peak.

At the update's shapes (``--learners`` stacked learners, batch 100, 2-180-180-180-4) each
product of one learner is timed as the update runs it, all in one run on one thread:

- ``rows``: :func:`madqn.kernels.gemm.chains_by_rows` (the kernel before tiling);
- ``tiled``: :func:`madqn.kernels.gemm._chains` (register tiles, the update's path now);
- ``mkl``: ``torch.bmm`` over the learners (MKL on x86-64), the same shape;
- against ``fma_peak_gflops`` (``benchmarks/fma_peak.c`` at the host's widest vector).

Each rate is the best of ``--rounds`` interleaved rounds of CPU time (``time.process_time``:
the machine may be shared). Every product's tiled and row outputs are checked equal in
their float32 bits before timing.
Usage: python benchmarks/product_speed.py [--learners 12] [--rounds 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch
from update_floor import fma_peak  # this directory: the script's own path

from madqn.kernels import gemm, tile

# (name, rows R, reduction K, columns J): o (R, J) = x (R, K) @ w (K, J), per learner
PRODUCTS = [
    ("forward 180x180", 100, 180, 180),
    ("weight grad 180x180", 180, 100, 180),
    ("input grad 180x180", 100, 180, 180),
    ("forward in 2-wide", 100, 2, 180),
    ("forward out 4-wide", 100, 180, 4),
    ("weight grad out 4-wide", 180, 100, 4),
    ("input grad out 4-wide", 100, 4, 180),
    ("weight grad in 2-wide", 2, 100, 180),
]


def _best_cpu_s(fn, reps: int, rounds: int) -> float:
    best = np.inf
    for _ in range(rounds):
        t0 = time.process_time()
        for _ in range(reps):
            fn()
        best = min(best, (time.process_time() - t0) / reps)
    return best


def measure(n: int, rounds: int, rng: np.random.Generator) -> list[dict]:
    """One row per product: GFLOP/s of rows, tiled and MKL, and bit identity."""
    rows = []
    for name, r, k, j in PRODUCTS:
        x = rng.standard_normal((n, r, k)).astype(np.float32)
        w = rng.standard_normal((n, k, j)).astype(np.float32)
        a, b = np.empty((n, r, j), np.float32), np.empty((n, r, j), np.float32)

        def by_rows(a=a, x=x, w=w):
            for i in range(n):
                gemm.chains_by_rows(a[i], x[i], w[i])

        def tiled(b=b, x=x, w=w):
            for i in range(n):
                gemm._chains(b[i], x[i], w[i])

        tx, tw, tout = torch.from_numpy(x), torch.from_numpy(w), torch.from_numpy(b.copy())
        by_rows(), tiled()
        same = bool(np.array_equal(a.view(np.uint32), b.view(np.uint32)))
        flop = 2.0 * n * r * k * j
        reps = max(1, int(2e8 / flop))
        t = {"rows": _best_cpu_s(by_rows, reps, rounds), "tiled": _best_cpu_s(tiled, reps, rounds),
             "mkl": _best_cpu_s(lambda tx=tx, tw=tw, tout=tout: torch.bmm(tx, tw, out=tout),
                                reps, rounds)}
        rows.append({"product": name, "shape": f"{n}x({r}x{k})@({k}x{j})", "bits_equal": same,
                     **{f"{key}_gflops": flop / v / 1e9 for key, v in t.items()}})
    return rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--learners", type=int, default=12)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--json", action="store_true", help="print one JSON object last")
    args = p.parse_args()
    torch.set_num_threads(1)
    peak, width = fma_peak()
    table = measure(args.learners, args.rounds, np.random.default_rng(0))
    print(f"tile {tile.MR} x {tile.NV * tile.V} (V = {tile.V}); FMA peak {peak:.1f} GFLOP/s "
          f"({width}-wide), one thread, CPU time, best of {args.rounds}")
    print(f"{'product':<24} {'rows':>6} {'tiled':>6} {'mkl':>6} {'x rows':>6} {'/mkl':>5} "
          f"{'/peak':>5} bits")
    for row in table:
        row["tiled_over_peak"] = row["tiled_gflops"] / peak
        print(f"{row['product']:<24} {row['rows_gflops']:6.1f} {row['tiled_gflops']:6.1f} "
              f"{row['mkl_gflops']:6.1f} {row['tiled_gflops'] / row['rows_gflops']:6.2f} "
              f"{row['tiled_gflops'] / row['mkl_gflops']:5.2f} {row['tiled_over_peak']:5.2f} "
              f"{'same' if row['bits_equal'] else 'DIFFER'}")
    if args.json:
        print(json.dumps({"fma_peak_gflops": peak, "fma_width": width, "products": table}))


if __name__ == "__main__":
    main()
