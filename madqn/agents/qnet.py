"""N independent MLPs held as stacked weight tensors.

The parameters of all ``N`` learners live in one flat buffer laid out learner by learner:
``flat.view(N, P)`` holds learner ``k``'s ``P`` parameters in row ``k``. Each layer is a
view ``(N, in, out)`` (weights) or ``(N, 1, out)`` (biases) into it, contiguous within a
learner, so a forward pass is one stacked product per layer and Adam is a handful of
element-wise operations over ``(N, P)`` with per-learner factors ``(N, 1)``. The
products are the project's own (:mod:`madqn.kernels.gemm`: each output one chain of
fused multiply-adds in index order, the same bits on every x86-64 host); the backward
pass is written out (the weight and input gradients per layer, the ReLU mask as
autograd computes it), so an update needs no autograd graph; activations live in
buffers allocated once per batch size. Learners share no weights and no gradients:
learner ``k``'s gradient is computed from its own slice only, and stacking more learners
(seeds, agents, conditions) changes nothing a learner computes.

:class:`madqn.agents.adam.StackedAdam` is the Adam over that flat buffer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch

from madqn.kernels import gemm


class StackedMLP:
    """``N`` MLPs ``sizes[0] -> ... -> sizes[-1]`` with ReLU between layers.

    seeds: one integer per learner; learner ``k``'s initial weights are ``nn.Linear``'s
    default ``U(-1/sqrt(fan_in), 1/sqrt(fan_in))`` drawn from a ``torch.Generator``
    seeded with ``seeds[k]`` alone.
    """

    def __init__(self, sizes: Sequence[int], seeds: Sequence[int]):
        if len(sizes) < 2 or any(int(s) < 1 for s in sizes):
            raise ValueError(f"sizes must list at least two positive widths, got {sizes!r}")
        if len(seeds) < 1:
            raise ValueError("need at least one learner seed")
        self.sizes = tuple(int(s) for s in sizes)
        self.n = n = len(seeds)
        self.shapes: list[tuple[int, int]] = []
        for fan_in, fan_out in zip(self.sizes[:-1], self.sizes[1:], strict=True):
            self.shapes += [(fan_in, fan_out), (1, fan_out)]
        self.per_learner = sum(a * b for a, b in self.shapes)
        offsets = np.cumsum([0] + [a * b for a, b in self.shapes])
        self._offsets = [(int(offsets[i]), int(offsets[i + 1]))  # (weights, bias) per layer
                         for i in range(0, len(self.shapes), 2)]
        self._scratches: dict[tuple, np.ndarray] = {}  # transposes for the backward pass
        self.numel = n * self.per_learner
        self.flat = torch.empty(self.numel)
        self.params = self.views(self.flat)
        self._buffers: dict[tuple[str, int], list[torch.Tensor]] = {}
        with torch.no_grad():
            for k, seed in enumerate(seeds):
                gen = torch.Generator().manual_seed(int(seed))
                for i in range(0, len(self.shapes), 2):
                    fan_in, fan_out = self.shapes[i]
                    bound = 1.0 / math.sqrt(fan_in)  # IEEE sqrt: x**0.5 is libm's pow, by CPU
                    w = (torch.rand(fan_out, fan_in, generator=gen) * 2 - 1) * bound
                    b = (torch.rand(fan_out, generator=gen) * 2 - 1) * bound
                    self.params[i][k] = w.T
                    self.params[i + 1][k, 0] = b

    def views(self, flat: torch.Tensor) -> list[torch.Tensor]:
        """Layer tensors ``[W1, b1, W2, b2, ...]`` (``(N, in, out)``, ``(N, 1, out)``) as
        views into ``flat`` ``(N * P,)``; each learner's slice is contiguous."""
        rows = flat.view(self.n, self.per_learner)
        out, off = [], 0
        for a, b in self.shapes:
            out.append(rows[:, off:off + a * b].view(self.n, a, b))
            off += a * b
        return out

    def _buffer(self, tag: str, batch: int) -> list[torch.Tensor]:
        """Per-layer output buffers ``(N, batch, out)`` for one use (``tag``), made once."""
        key = (tag, batch)
        if key not in self._buffers:  # zeros: rows of learners left out stay finite
            self._buffers[key] = [torch.zeros(self.n, batch, b) for a, b in self.shapes[::2]]
        return self._buffers[key]

    def _scratch(self, key: tuple, shape: tuple[int, int]) -> np.ndarray:
        """A float32 scratch array ``shape`` for one use (``key``), made once."""
        if key not in self._scratches:
            self._scratches[key] = np.empty(shape, np.float32)
        return self._scratches[key]

    @torch.no_grad()
    def forward(self, x: torch.Tensor, flat: torch.Tensor | None = None,
                tag: str = "forward", runs: Sequence[tuple[int, int]] | None = None
                ) -> torch.Tensor:
        """``x`` ``(N, B, in)`` -> ``(N, B, out)`` with the parameters in ``flat``.

        The result is a buffer reused by the next call with the same ``tag`` and ``B``.
        ``runs``: compute only learner rows ``lo:hi`` of each ``(lo, hi)`` (default all);
        the other rows of the result keep what they held.
        """
        return self.forward_cache(x, flat, tag, runs)[0]

    __call__ = forward

    @torch.no_grad()
    def forward_cache(self, x: torch.Tensor, flat: torch.Tensor | None = None,
                      tag: str = "cache", runs: Sequence[tuple[int, int]] | None = None
                      ) -> tuple[torch.Tensor, list[torch.Tensor]]:
        """Forward pass that also returns each layer's input (for :meth:`backward`).

        Outputs and inputs are buffers reused by the next call with the same ``tag``.
        """
        params = (self.flat if flat is None else flat).numpy()
        bufs = self._buffer(tag, x.shape[1])
        runs = [(0, self.n)] if runs is None else runs
        inputs = []
        n_layers = len(bufs)
        for i, out in enumerate(bufs):
            inputs.append(x)
            w_off, b_off = self._offsets[i]
            xa, oa = _f32(x), out.numpy()
            # a slice of the batch computes each learner's product exactly as the whole
            for lo, hi in runs:
                gemm.forward(params, self.per_learner, w_off, b_off, xa, oa, lo, hi,
                             i < n_layers - 1)
            x = out
        return x, inputs

    @torch.no_grad()
    def backward(self, inputs: list[torch.Tensor], grad_out: torch.Tensor,
                 grad_flat: torch.Tensor, runs: Sequence[tuple[int, int]] | None = None
                 ) -> None:
        """Write ``d loss / d params`` into ``grad_flat`` given ``d loss / d output``.

        inputs: from :meth:`forward_cache`; grad_out: ``(N, B, out)``; ``runs`` as in
        :meth:`forward` (the gradient rows of the other learners keep what they held).
        """
        grads, params = grad_flat.numpy(), self.flat.numpy()
        bufs = self._buffer("backward", grad_out.shape[1])
        runs = [(0, self.n)] if runs is None else runs
        per = self.per_learner
        for lo, hi in runs:
            dz = _f32(grad_out)  # dL/dz_last = dL/dQ (no ReLU on the output)
            for i in reversed(range(len(inputs))):
                x = _f32(inputs[i])  # x_i, layer i's input: z_i = x_i W_i + b_i
                w_off, b_off = self._offsets[i]
                # dL/dW_i = x_i^T dL/dz_i, dL/db_i = sum_batch dL/dz_i
                gemm.grad_params(x, dz, grads, per, w_off, b_off, lo, hi,
                                 self._scratch(("xt", i, x.shape[1]), (x.shape[2], x.shape[1])))
                if i > 0:
                    # dL/dz_{i-1} = dL/dz_i W_i^T where layer i's input relu(z_{i-1}) > 0
                    d_in = bufs[i - 1].numpy()
                    gemm.grad_input(dz, params, per, w_off, x, d_in,
                                    self._scratch(("wt", i), self.shapes[2 * i][::-1]), lo, hi)
                    dz = d_in


def _f32(t: torch.Tensor) -> np.ndarray:
    """A float32 tensor as a C-contiguous array (shared memory where it already is one)."""
    return np.ascontiguousarray(t.numpy(), dtype=np.float32)


def flop_per_update(sizes: Sequence[int], batch: int) -> int:
    """Multiply-add FLOP (2 per MAC) of one DQN update of one learner: forward of the
    evaluate net, forward of the target net, backward of the evaluate net (weight
    gradients of every layer, input gradients of every layer but the first).

    ``2 B sum(in*out)`` per forward, ``2 B (sum(in*out) + sum_{l>1}(in*out))`` backward.
    """
    macs = [a * b for a, b in zip(sizes[:-1], sizes[1:], strict=True)]
    return 2 * batch * (2 * sum(macs) + sum(macs) + sum(macs[1:]))


def row_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[(start, stop), ...]`` of the runs of True in the bool vector ``mask``."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]
