"""N independent MLPs held as stacked weight tensors.

The parameters of all ``N`` learners live in one flat buffer laid out learner by learner:
``flat.view(N, P)`` holds learner ``k``'s ``P`` parameters in row ``k``. Each layer is a
view ``(N, in, out)`` (weights) or ``(N, 1, out)`` (biases) into it, contiguous within a
learner, so a forward pass is one batched matmul per layer (``torch.baddbmm``) and
Adam is a handful of element-wise operations over ``(N, P)`` with per-learner factors
``(N, 1)``. The backward pass is written out (two ``bmm`` per layer, the ReLU mask as
autograd computes it), so an update needs no autograd graph; activations live in
buffers allocated once per batch size. Learners share no weights and no gradients:
learner ``k``'s gradient is computed from its own slice only, and stacking more learners
(seeds, agents, conditions) changes nothing a learner computes.

:class:`madqn.agents.adam.StackedAdam` is the Adam over that flat buffer.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

# aten's ReLU backward (what autograd runs for nn.ReLU), with an output buffer
_relu_backward = torch.ops.aten.threshold_backward.grad_input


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
        self.numel = n * self.per_learner
        self.flat = torch.empty(self.numel)
        self.params = self.views(self.flat)
        self._buffers: dict[tuple[str, int], list[torch.Tensor]] = {}
        with torch.no_grad():
            for k, seed in enumerate(seeds):
                gen = torch.Generator().manual_seed(int(seed))
                for i in range(0, len(self.shapes), 2):
                    fan_in, fan_out = self.shapes[i]
                    bound = 1.0 / fan_in**0.5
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
        ps = self.params if flat is None else self.views(flat)
        bufs = self._buffer(tag, x.shape[1])
        runs = [(0, self.n)] if runs is None else runs
        inputs = []
        n_layers = len(bufs)
        for i, out in enumerate(bufs):
            inputs.append(x)
            w, b = ps[2 * i], ps[2 * i + 1]
            # a slice of the batch computes each learner's product exactly as the whole
            for lo, hi in runs:
                torch.baddbmm(b[lo:hi], x[lo:hi], w[lo:hi], out=out[lo:hi])
                if i < n_layers - 1:
                    torch.relu_(out[lo:hi])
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
        grads = self.views(grad_flat)
        bufs = self._buffer("backward", grad_out.shape[1])
        runs = [(0, self.n)] if runs is None else runs
        for lo, hi in runs:
            dz = grad_out[lo:hi]  # dL/dz_last = dL/dQ (no ReLU on the output)
            for i in reversed(range(len(inputs))):
                x = inputs[i][lo:hi]  # x_i, layer i's input: z_i = x_i W_i + b_i
                # dL/dW_i = x_i^T dL/dz_i (the matmul sums over the batch)
                torch.bmm(x.transpose(1, 2), dz, out=grads[2 * i][lo:hi])
                # dL/db_i = sum_batch dL/dz_i
                torch.sum(dz, dim=1, keepdim=True, out=grads[2 * i + 1][lo:hi])
                if i > 0:
                    # the input of layer i is relu(z_{i-1}); its positive part passes gradient
                    d_in = bufs[i - 1][lo:hi]
                    # dL/dx_i = dL/dz_i W_i^T
                    torch.bmm(dz, self.params[2 * i][lo:hi].transpose(1, 2), out=d_in)
                    # dL/dz_{i-1} = dL/dx_i * 1[x_i > 0]
                    dz = _relu_backward(d_in, x, 0, grad_input=d_in)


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
