"""N independent MLPs held as stacked weight tensors, and one fused Adam over them.

Learner ``k`` owns slice ``k`` of every layer tensor: weights ``(N, in, out)`` and biases
``(N, 1, out)``. All layer tensors are contiguous views into one flat parameter buffer,
so Adam is a handful of element-wise operations over that buffer. A forward pass is one
batched matmul per layer (``torch.baddbmm``); the backward pass is written out (two
``bmm`` per layer), so the update needs no autograd graph. Learners share no weights and
no gradients: learner ``k``'s gradient is computed from its own slice only.

:class:`StackedAdam` is Adam with the arithmetic of ``torch.optim.Adam``, a step count
per learner and a per-learner mask: a learner left out of an update keeps its weights,
moments and step count bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch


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
        self.shapes = []
        for fan_in, fan_out in zip(self.sizes[:-1], self.sizes[1:], strict=True):
            self.shapes += [(fan_in, fan_out), (1, fan_out)]
        self.numel = sum(n * a * b for a, b in self.shapes)
        self.flat = torch.empty(self.numel)
        self.params = self.views(self.flat)
        # learner index of every element of the flat buffer (per-learner Adam factors)
        self.learner_of = torch.cat([torch.arange(n).repeat_interleave(a * b)
                                     for a, b in self.shapes])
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
        """Layer tensors ``[W1, b1, W2, b2, ...]`` as contiguous views into ``flat``."""
        out, off = [], 0
        for a, b in self.shapes:
            size = self.n * a * b
            out.append(flat[off:off + size].view(self.n, a, b))
            off += size
        return out

    @torch.no_grad()
    def forward(self, x: torch.Tensor, flat: torch.Tensor | None = None) -> torch.Tensor:
        """``x`` ``(N, B, in)`` -> ``(N, B, out)`` with the parameters in ``flat``."""
        return self.forward_cache(x, flat)[0]

    __call__ = forward

    @torch.no_grad()
    def forward_cache(self, x: torch.Tensor, flat: torch.Tensor | None = None
                      ) -> tuple[torch.Tensor, list[torch.Tensor]]:
        """Forward pass that also returns each layer's input (for :meth:`backward`)."""
        ps = self.params if flat is None else self.views(flat)
        inputs = []
        n_layers = len(ps) // 2
        for i in range(n_layers):
            inputs.append(x)
            x = torch.baddbmm(ps[2 * i + 1], x, ps[2 * i])
            if i < n_layers - 1:
                x = torch.relu_(x)
        return x, inputs

    @torch.no_grad()
    def backward(self, inputs: list[torch.Tensor], grad_out: torch.Tensor,
                 grad_flat: torch.Tensor) -> None:
        """Write ``d loss / d params`` into ``grad_flat`` given ``d loss / d output``.

        inputs: from :meth:`forward_cache`; grad_out: ``(N, B, out)``.
        """
        grads = self.views(grad_flat)
        dz = grad_out
        for i in reversed(range(len(inputs))):
            torch.bmm(inputs[i].transpose(1, 2), dz, out=grads[2 * i])
            torch.sum(dz, dim=1, keepdim=True, out=grads[2 * i + 1])
            if i > 0:
                # the input of layer i is relu(z_{i-1}); its positive part passes gradient
                dz = torch.bmm(dz, self.params[2 * i].transpose(1, 2)).mul_(inputs[i] > 0)


class StackedAdam:
    """Adam over a flat parameter buffer with a step count and a mask per learner.

    params: the flat buffer ``(P,)``; learner_of: learner index of each element ``(P,)``.
    """

    def __init__(self, params: torch.Tensor, learner_of: torch.Tensor, n: int,
                 lr: float = 1e-4, betas: tuple[float, float] = (0.9, 0.999), eps: float = 1e-8):
        if not lr > 0:
            raise ValueError(f"lr must be positive, got {lr!r}")
        self.params, self.learner_of = params, learner_of
        self.lr, self.betas, self.eps = float(lr), (float(betas[0]), float(betas[1])), float(eps)
        self.exp_avg = torch.zeros_like(params)
        self.exp_avg_sq = torch.zeros_like(params)
        self.steps = torch.zeros(n, dtype=torch.int64)

    @torch.no_grad()
    def step(self, grad: torch.Tensor, mask: torch.Tensor | None = None) -> None:
        """One Adam step with ``grad`` ``(P,)`` for learners in ``mask`` (bool ``(N,)``)."""
        b1, b2 = self.betas
        p, ea, eas = self.params, self.exp_avg, self.exp_avg_sq
        full = mask is None or bool(mask.all())
        if full:
            self.steps += 1
        else:
            self.steps += mask.to(torch.int64)
        t = self.steps.clamp(min=1).to(torch.float64)
        # bias corrections in double precision per learner, as torch.optim.Adam does
        step_size = self.lr / (1.0 - b1**t)
        bc2_sqrt = torch.sqrt(1.0 - b2**t)
        if full and bool((self.steps == self.steps[0]).all()):
            ea.lerp_(grad, 1 - b1)
            eas.mul_(b2).addcmul_(grad, grad, value=1 - b2)
            denom = (eas.sqrt() / float(bc2_sqrt[0])).add_(self.eps)
            p.addcdiv_(ea, denom, value=-float(step_size[0]))
            return
        lo = self.learner_of
        new_ea = ea.lerp(grad, 1 - b1)
        new_eas = eas.mul(b2).addcmul_(grad, grad, value=1 - b2)
        denom = (new_eas.sqrt() / bc2_sqrt.to(torch.float32)[lo]).add_(self.eps)
        new_p = p - step_size.to(torch.float32)[lo] * new_ea / denom
        if full:
            ea.copy_(new_ea), eas.copy_(new_eas), p.copy_(new_p)
            return
        keep = mask[lo]
        ea.copy_(torch.where(keep, new_ea, ea))
        eas.copy_(torch.where(keep, new_eas, eas))
        p.copy_(torch.where(keep, new_p, p))
