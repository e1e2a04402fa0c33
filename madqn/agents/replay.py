"""Preallocated ring buffers, one per learner, with seeded sampling per learner.

All ``N`` buffers live in arrays of shape ``(N, capacity, ...)``; learner ``k`` writes
only row ``k`` and samples with its own ``numpy.random.Generator``, so its contents and
its minibatches do not depend on how many other learners share the arrays.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class StackedReplay:
    """``N`` replay buffers of ``capacity`` transitions ``(s, a, r, s', terminated)``.

    state_dim: length of a state vector. rngs: one Generator per learner (sampling).
    """

    def __init__(self, n: int, capacity: int, state_dim: int, rngs: Sequence[np.random.Generator]):
        if n < 1 or capacity < 1 or state_dim < 1:
            raise ValueError("n, capacity and state_dim must be >= 1")
        if len(rngs) != n:
            raise ValueError(f"need one generator per learner: {n}, got {len(rngs)}")
        self.n, self.capacity, self.state_dim = n, capacity, state_dim
        self.rngs = list(rngs)
        self.s = np.zeros((n, capacity, state_dim), dtype=np.float32)
        self.s2 = np.zeros((n, capacity, state_dim), dtype=np.float32)
        self.a = np.zeros((n, capacity), dtype=np.int64)
        self.r = np.zeros((n, capacity), dtype=np.float32)
        self.term = np.zeros((n, capacity), dtype=np.float32)
        self.ptr = np.zeros(n, dtype=np.int64)
        self.size = np.zeros(n, dtype=np.int64)

    def add(self, s: np.ndarray, a: np.ndarray, r: np.ndarray, s2: np.ndarray,
            term: np.ndarray, active: np.ndarray) -> None:
        """Store one transition for each learner in ``active`` (bool ``(N,)``).

        s, s2: ``(N, state_dim)``; a: ``(N,)`` action indices; r: ``(N,)``; term: ``(N,)``
        true terminations (no bootstrap).
        """
        k = np.flatnonzero(active)
        if k.size == 0:
            return
        p = self.ptr[k]
        self.s[k, p] = s[k]
        self.s2[k, p] = s2[k]
        self.a[k, p] = a[k]
        self.r[k, p] = r[k]
        self.term[k, p] = term[k]
        self.ptr[k] = (p + 1) % self.capacity
        self.size[k] = np.minimum(self.size[k] + 1, self.capacity)

    def sample(self, learners: np.ndarray, batch_size: int) -> tuple[np.ndarray, ...]:
        """Uniform minibatches for ``learners`` (indices ``(M,)``), each ``(M, B, ...)``."""
        learners = np.asarray(learners, dtype=np.int64)
        if np.any(self.size[learners] == 0):
            raise ValueError("cannot sample from an empty buffer")
        idx = np.stack([self.rngs[k].integers(0, self.size[k], size=batch_size)
                        for k in learners])
        rows = learners[:, None]
        return (self.s[rows, idx], self.a[rows, idx], self.r[rows, idx],
                self.s2[rows, idx], self.term[rows, idx])

    # -- checkpointing ------------------------------------------------------------------
    ARRAYS = ("s", "s2", "a", "r", "term", "ptr", "size")

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in self.ARRAYS}

    def load_arrays(self, arrays: dict[str, np.ndarray], learners: np.ndarray | None = None
                    ) -> None:
        """Load all arrays, or only rows ``learners`` from arrays holding those rows."""
        for name in self.ARRAYS:
            dst = getattr(self, name)
            src = np.asarray(arrays[name], dtype=dst.dtype)
            want = dst.shape if learners is None else (len(learners),) + dst.shape[1:]
            if src.shape != want:
                raise ValueError(f"replay array {name!r} has shape {src.shape}, expected {want}")
            if learners is None:
                dst[...] = src
            else:
                dst[learners] = src
