"""A run's state between episodes, so that a run stopped by a lost robot link resumes where
it was: every array, tensor, generator and number a controller or plant holds.

:func:`capture` walks an object's attributes (nested objects, lists, tuples, dicts with
string keys) into a tree of plain values that ``torch.load(..., weights_only=True)``
reads back: tensors as tensors, numpy arrays and scalars as ``(dtype, shape, bytes)``,
numpy and torch generators as their states. :func:`restore` writes a tree back into an
object built the same way, in place (an array another object shares stays shared), so
that the resumed run computes the same bits as one never interrupted (tested).
Functions, modules, classes and dicts with other keys are skipped: code, not state.
"""

from __future__ import annotations

import dataclasses
import inspect
import types
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import torch

if TYPE_CHECKING:
    from madqn.loop import ControlLoop

_PLAIN = (bool, int, float, str, type(None))


class Checkpoints(Protocol):
    """Where a run keeps its state (the pipeline writes files; tests keep it in memory)."""

    def load(self) -> dict | None: ...

    def save(self, state: dict) -> None: ...


def run_state(loop: ControlLoop, episodes: int) -> dict:
    """A one-slot run's state after its ``episodes``-th finished episode: the controller,
    a local plant (a robot keeps its own), the global torch generator and the rows."""
    if len(loop.plants) != 1:
        raise ValueError(f"checkpoints are for one seed slot (a robot), got {len(loop.plants)}")
    plant = loop.plants[0]
    return {"episodes": int(episodes), "controller": capture(loop.ctrl),
            "plant": None if plant.name == "remote" else capture(plant),
            "obs": None if plant.name == "remote" else capture(loop.obs[0]),
            "torch_rng": torch.get_rng_state(),
            "steps": _columns(loop.rows), "episode_rows": _columns(loop.episode_rows)}


def resume_run(checkpoints: Checkpoints, loop: ControlLoop) -> int:
    """Restore the saved state into a freshly built run (its plant reset): the number of
    episodes already done (0 if nothing was saved). The earlier rows go to the recorder
    again, each episode's steps before its summary."""
    state = checkpoints.load()
    if state is None:
        return 0
    run_state(loop, 0)  # the same one-slot check
    restore(loop.ctrl, state["controller"])
    if state["plant"] is not None:  # a local plant continues from where it was
        restore(loop.plants[0], state["plant"])
        fields = {k: _value(None, n) for k, n in state["obs"][1].items() if n is not None}
        loop.obs[0] = dataclasses.replace(loop.obs[0], **fields)  # an Observation is frozen
    torch.set_rng_state(state["torch_rng"])
    loop.rows, loop.episode_rows = _rows(state["steps"]), _rows(state["episode_rows"])
    loop.row_slot, loop.episode_slot = [0] * len(loop.rows), [0] * len(loop.episode_rows)
    rec = loop.recorders[0]
    if rec is not None:
        steps = iter(loop.rows)
        pending = next(steps, None)
        for ep in loop.episode_rows:
            while pending is not None and pending["episode"] <= ep["episode"]:
                rec.on_step(pending, None)
                pending = next(steps, None)
            rec.on_episode(ep)
    return int(state["episodes"])


def _columns(rows: list[dict]) -> dict[str, list]:
    """Rows as columns of Python scalars (``torch.load(weights_only=True)`` reads them)."""
    keys = list(rows[0]) if rows else []
    return {k: [v.item() if isinstance(v, np.generic) else v for v in (r[k] for r in rows)]
            for k in keys}


def _rows(columns: dict[str, list]) -> list[dict]:
    return [dict(zip(columns, vals, strict=True)) for vals in zip(*columns.values(), strict=True)]


def capture(obj: Any) -> dict:
    """The state tree of ``obj``'s attributes (see the module docstring)."""
    return _node(obj, set()) or ("o", {})


def _skipped(v: Any) -> bool:
    return (isinstance(v, type | types.ModuleType) or inspect.isroutine(v)
            or (callable(v) and not hasattr(v, "__dict__")))


def _node(v: Any, seen: set[int]):
    if isinstance(v, _PLAIN):
        return ("v", v)
    if isinstance(v, torch.Tensor):
        return ("t", v.detach().cpu().clone())
    if isinstance(v, np.ndarray | np.generic):
        a = np.asarray(v)
        if a.dtype == object:
            return None
        return ("a" if isinstance(v, np.ndarray) else "s", a.dtype.str, a.shape, a.tobytes())
    if isinstance(v, np.random.Generator):
        return ("g", v.bit_generator.state)
    if isinstance(v, torch.Generator):
        return ("tg", v.get_state())
    if id(v) in seen or _skipped(v):
        return None  # shared objects are restored once, where first met
    seen.add(id(v))
    if isinstance(v, list | tuple):
        return ("l" if isinstance(v, list) else "u", [_node(x, seen) for x in v])
    if isinstance(v, dict):
        if not all(isinstance(k, str) for k in v):
            return None
        return ("d", {k: _node(x, seen) for k, x in v.items()})
    if hasattr(v, "__dict__"):
        return ("o", {k: _node(x, seen) for k, x in vars(v).items()})
    return None


def restore(obj: Any, tree) -> None:
    """Write a :func:`capture` tree back into ``obj`` (built as the captured one was)."""
    _restore_into(obj, tree)


def _restore_into(obj: Any, node) -> None:
    params = getattr(obj, "__dataclass_params__", None)
    if params is not None and params.frozen:
        return  # a frozen config: the object built the same way holds the same values
    for k, sub in node[1].items():
        if sub is None or not hasattr(obj, k):
            continue
        cur = getattr(obj, k)
        new = _value(cur, sub)
        if new is not cur and not (isinstance(new, _PLAIN) and type(new) is type(cur)
                                   and new == cur):  # a frozen config keeps its fields
            setattr(obj, k, new)


def _value(cur: Any, node):
    """The restored value for ``node``: ``cur`` itself, written in place, where it can be."""
    kind = node[0]
    if kind == "v":
        return node[1]
    if kind == "t":
        saved = node[1]
        if isinstance(cur, torch.Tensor) and cur.shape == saved.shape and \
                cur.dtype == saved.dtype:
            with torch.no_grad():
                cur.copy_(saved)
            return cur
        return saved.clone()
    if kind in ("a", "s"):
        arr = np.frombuffer(node[3], dtype=np.dtype(node[1])).reshape(node[2])
        if kind == "s":
            return arr[()]
        if isinstance(cur, np.ndarray) and cur.shape == arr.shape and cur.dtype == arr.dtype \
                and cur.flags.writeable:
            np.copyto(cur, arr)
            return cur
        return arr.copy()
    if kind == "g":
        cur.bit_generator.state = node[1]
        return cur
    if kind == "tg":
        cur.set_state(node[1])
        return cur
    if kind in ("l", "u"):
        items = node[1]
        if isinstance(cur, list | tuple) and len(cur) == len(items):
            out = [x if n is None else _value(x, n) for x, n in zip(cur, items, strict=True)]
            if isinstance(cur, list):
                cur[:] = out
                return cur
            return cur if all(a is b for a, b in zip(out, cur, strict=True)) else tuple(out)
        return None if any(n is None for n in items) else _plain(node)
    if kind == "d":
        if isinstance(cur, dict):
            for k, n in node[1].items():
                if n is not None:
                    cur[k] = _value(cur.get(k), n)
            return cur
        return _plain(node)
    if kind == "o":
        _restore_into(cur, node)
        return cur
    raise ValueError(f"unknown checkpoint node {kind!r}")


def _plain(node):
    """A list, tuple or dict rebuilt from its tree (no object to write into)."""
    if node[0] == "d":
        return {k: _value(None, n) for k, n in node[1].items() if n is not None}
    items = [_value(None, n) for n in node[1]]
    return items if node[0] == "l" else tuple(items)
