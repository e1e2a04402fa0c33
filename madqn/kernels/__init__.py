"""Kernels the project owns so that a run gives the same bits on every x86-64 host.

Libraries pick code by CPU: numpy's ufuncs (SVML or Highway paths on AVX-512 hosts),
BLAS/LAPACK (OpenBLAS, MKL) and ATen's vectorised reductions. The modules here replace
them on the run's path with scalar IEEE code (numba, no fastmath) whose order is written
out: :mod:`madqn.kernels.libm` for elementwise functions (docs/models.md, "Portable
numerics").
"""
