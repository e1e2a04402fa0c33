"""Resolve a stage and its upstream stages through the cache, computing what is missing.

A stage module in ``pipeline/stages`` (registered in ``pipeline.engine.registry.STAGES``)
declares ``CONFIG`` (the config keys its result depends on), ``upstream(cfg)`` (the
stages it reads) and ``compute(ctx) -> meta`` (``pipeline.engine.registry.StageModule``). The
cache key of a stage hashes its name, those config keys (resolved, volatile keys
removed), the keys of its upstream stages, a fingerprint of the code and the library
versions, so a changed parameter recomputes only what depends on it.
"""

from __future__ import annotations

import importlib
import logging
import multiprocessing as mp
import os
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError

from pipeline.engine import cache as cache_mod
from pipeline.engine import cores, registry, why
from pipeline.engine.context import StageContext
from pipeline.engine.progress import quiet_libraries
from pipeline.engine.registry import STAGE_NAMES, StageModule

log = logging.getLogger("pipeline")

# keys that never change a result: where a remote robot listens, how long to wait for it
VOLATILE = ("plant.host", "plant.port", "plant.token", "plant.tls_ca", "plant.tls_fingerprint",
            "plant.connect_timeout_s", "plant.read_timeout_s", "cache", "threads", "jobs",
            "stack_slots", "stage", "hydra")


def torch_threads(cfg: DictConfig, side_by_side: int) -> int:
    """Torch intra-op threads for one stage process while ``side_by_side`` stage
    processes (itself included) compute at once: ``cfg.threads`` if positive, else the
    machine's cores shared out (both cores for a stage alone, one each for two).

    The learners' results do not depend on the thread count (batched matmuls and
    element-wise ops split over independent outputs), only their speed does.
    """
    if int(cfg.threads) > 0:
        return int(cfg.threads)
    return max(1, (os.cpu_count() or 1) // max(1, int(side_by_side)))


def _in_multirun() -> bool:
    """True inside a Hydra sweep, whose launcher may run jobs side by side."""
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN
    except (ImportError, ValueError):
        return False


def stage_module(name: str) -> StageModule:
    """The module of a registered stage (``pipeline.engine.registry.STAGES``)."""
    if name not in STAGE_NAMES:
        raise ValueError(f"unknown stage {name!r}; valid names: {', '.join(STAGE_NAMES)}")
    mod = importlib.import_module(f"pipeline.stages.{name}")
    if not isinstance(mod, StageModule):
        raise TypeError(f"pipeline.stages.{name} lacks CONFIG, upstream or compute")
    return mod


def config_slice(cfg: DictConfig, keys: tuple[str, ...]) -> dict:
    """The resolved sub-config a stage depends on, without volatile keys."""
    full = OmegaConf.to_container(cfg, resolve=True)
    out = {}
    for k in keys:
        node = full
        for part in k.split("."):
            node = node[part]
        out[k] = node
    for v in VOLATILE:
        head, _, tail = v.partition(".")
        if head in out and tail and isinstance(out[head], dict):
            out[head].pop(tail, None)
        elif v in out:
            out.pop(v)
    return out


class UndeclaredConfigKey(KeyError):
    """A stage's ``compute`` read a config key outside its ``CONFIG`` (and the volatile
    keys): such a read would be a stale cache hit when that key changes."""


def strict_config(cfg: DictConfig, keys: tuple[str, ...]) -> DictConfig:
    """The config a stage's ``compute`` sees: only ``keys`` (dotted; a parent brings its
    whole subtree) and the volatile keys, resolved, in struct mode, so that reading any
    other key raises ``omegaconf.errors.ConfigAttributeError`` (reported by the runner
    as :class:`UndeclaredConfigKey`)."""
    full = OmegaConf.to_container(cfg, resolve=True)
    out: dict = {}
    for k in (*keys, *VOLATILE):
        node, parts = full, k.split(".")
        try:
            for part in parts:
                node = node[part]
        except (KeyError, TypeError):
            continue  # a volatile key this config does not have (e.g. hydra)
        dest = out
        for part in parts[:-1]:
            dest = dest.setdefault(part, {})
        dest[parts[-1]] = node
    strict = OmegaConf.create(out)
    OmegaConf.set_struct(strict, True)
    return strict


class Resolver:
    """Computes stage entries for one configuration, memoised within the process."""

    def __init__(self, cfg: DictConfig, code: str | None = None):
        self.cfg = cfg
        self.cache = cache_mod.Cache(cfg.cache.dir)
        # workers get the parent's fingerprint: one run, one set of keys
        self.code = code or cache_mod.source_fingerprint()
        self.versions = cache_mod.library_versions()
        self.entries: dict[str, cache_mod.Entry] = {}
        self.keys: dict[str, str] = {}
        # per stage, the (config slice, key_extra) its key hashed: compute and its why
        # reuse them (the robustness map's key_extra resolves every point's stages)
        self.inputs: dict[str, tuple[dict, dict]] = {}

    def key(self, name: str) -> str:
        """Cache key of a stage; pure (upstream keys are hashed, nothing is computed)."""
        if name not in self.keys:
            mod = stage_module(name)
            extra = registry.key_extra(mod, self.cfg)
            config = config_slice(self.cfg, mod.CONFIG)
            self.inputs[name] = (config, extra)
            ups = {u: self.key(u) for u in mod.upstream(self.cfg)}
            self.keys[name] = cache_mod.make_key(name, dict(config, **extra), ups, self.code,
                                                 self.versions_of(name))
        return self.keys[name]

    def versions_of(self, name: str) -> dict[str, str]:
        """The library versions that key stage ``name``: MuJoCo's only where it runs (the
        dynamic twin's stages, and those declaring it in ``LIBRARIES``)."""
        config, _ = self.inputs[name]
        plant = config.get("plant") if isinstance(config.get("plant"), dict) else {}
        libs = getattr(stage_module(name), "LIBRARIES", ())
        if plant.get("kind") == "mujoco":
            libs = (*libs, "mujoco")
        return {**self.versions, **cache_mod.library_versions(libs, base=False)}

    def ensure(self, name: str, force: bool = False) -> cache_mod.Entry:
        if name in self.entries and not force:
            return self.entries[name]

        mod = stage_module(name)
        key = self.key(name)
        hit = None if force else self.cache.lookup(name, key)
        if hit is not None:
            log.info("[%s] cached %s", name, key)
            self.entries[name] = hit
            return hit
        ups = {u: self.ensure(u) for u in mod.upstream(self.cfg)}
        config, extra = self.inputs[name]
        upstream_keys = {u: e.key for u, e in ups.items()}
        t0 = time.time()
        computed = []

        def compute(tmp):
            reason = why.explain(why.newest_manifest(self.cache.root / name, key),
                                 dict(config, **extra), upstream_keys, self.code,
                                 self.versions_of(name))
            log.info("[%s] computing %s: %s", name, key, reason)
            computed.append(time.time())
            strict = getattr(mod, "STRICT", True)
            ctx = StageContext(name=name,
                               cfg=strict_config(self.cfg, mod.CONFIG) if strict else self.cfg,
                               workdir=tmp, upstream=ups, key=key,
                               config=config)
            try:
                meta = mod.compute(ctx)
            except BaseException as exc:
                ctx.abort()  # the failed run's log stays a complete MCAP
                if not isinstance(exc, ConfigAttributeError | ConfigKeyError):
                    raise
                raise UndeclaredConfigKey(
                    f"stage {name} read config key {exc.full_key!r}, which is not in its "
                    f"CONFIG (pipeline/stages/{name}.py): add it there, or the cache would "
                    "return a stale result when it changes") from exc
            return ctx.finish(meta)

        entry = self.cache.get_or_compute(
            name, key, compute, force=force,
            manifest_extra={"versions": self.versions_of(name), "code": self.code,
                            "upstream": upstream_keys, "key_extra": extra},
            on_wait=lambda: log.info("[%s] waiting: another run is computing %s", name, key))
        if computed:
            log.info("[%s] done in %.1f s -> %s", name, time.time() - computed[0], entry.path)
        else:
            log.info("[%s] cached %s (computed by another run while this one waited %.1f s)",
                     name, key, time.time() - t0)
        self.entries[name] = entry
        return entry

    def upstream_closure(self, name: str) -> list[str]:
        """Every stage ``name`` depends on, upstream first (``name`` excluded)."""
        order: list[str] = []

        def visit(n: str) -> None:
            for u in stage_module(n).upstream(self.cfg):
                if u not in order:
                    visit(u)
                    order.append(u)

        visit(name)
        return order

    def prefetch(self, name: str, jobs: int) -> None:
        """Compute the missing upstream stages of ``name`` in ``jobs`` processes.

        Stages whose inputs are ready run side by side (the training stages, then the
        experiments that read the trained weights); each is an ordinary cached stage.
        Ready stages start longest remaining path first (``registry.Stage.cost_s``), so
        the longest chain (hw_train -> nitinol by default) is not queued behind short stages.
        A stage started while no other runs gets every core's torch threads, stages started
        side by side a share; a stage too short to matter (under a twentieth of the
        longest path starting with it) does not start beside a longer one, which would
        cost that one its second thread for the whole of its run. A stage left running
        alone takes the freed core within a second (:mod:`pipeline.engine.cores`).
        """
        missing = [s for s in self.upstream_closure(name)
                   if self.cache.lookup(s, self.key(s)) is None]
        if jobs <= 1 or len(missing) <= 1:
            return
        deps = {s: {u for u in stage_module(s).upstream(self.cfg) if u in missing}
                for s in missing}
        path = critical_paths(deps)
        done: set[str] = set()
        running: dict = {}
        ctx = mp.get_context("spawn")
        n_running = ctx.RawValue("i", 0)  # read by the workers' control loops
        follow = n_running if int(self.cfg.threads) <= 0 else None
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=cores.follow,
                                 initargs=(follow,)) as pool:
            while len(done) < len(missing):
                ready = [s for s in missing
                         if s not in done and s not in running.values() and deps[s] <= done]
                picks = next_to_start(ready, path, jobs - len(running))
                threads = torch_threads(self.cfg, len(running) + len(picks))
                for s in picks:
                    fut = pool.submit(_compute_in_worker, self.cfg, s, self.code, threads)
                    running[fut] = s
                n_running.value = len(running)
                finished, _ = wait(list(running), return_when=FIRST_COMPLETED)
                for fut in finished:
                    fut.result()  # re-raises a stage's error here
                    done.add(running.pop(fut))


def next_to_start(ready: list[str], path: dict[str, float], free: int) -> list[str]:
    """The ready stages to start in ``free`` slots: longest remaining ``path`` first,
    without a stage under a twentieth of the first's path beside it."""
    picks = sorted(ready, key=lambda s: -path[s])[:max(0, free)]
    return picks[:1] + [s for s in picks[1:] if path[s] >= path[picks[0]] / 20]


def critical_paths(deps: dict[str, set[str]]) -> dict[str, float]:
    """For each stage of ``deps`` (stage -> the stages it waits for), the summed
    ``cost_s`` of the longest chain of stages from it to the end, itself included."""
    later = {s: [t for t in deps if s in deps[t]] for s in deps}
    out: dict[str, float] = {}

    def length(s: str) -> float:
        if s not in out:
            out[s] = registry.STAGES[s].cost_s + max((length(t) for t in later[s]), default=0.0)
        return out[s]

    for s in deps:
        length(s)
    return out


def _compute_in_worker(cfg: DictConfig, name: str, code: str, threads: int) -> str:
    import torch

    logging.basicConfig(level=logging.INFO, format="%(message)s")
    quiet_libraries()
    torch.set_num_threads(threads)
    Resolver(cfg, code=code).ensure(name)
    return name


def run(cfg: DictConfig) -> cache_mod.Entry:
    """Run ``cfg.stage.name`` (and upstream stages as needed)."""
    import torch

    # a sweep's jobs may run side by side: one thread each unless cfg.threads says
    torch.set_num_threads(1 if _in_multirun() and int(cfg.threads) <= 0
                          else torch_threads(cfg, 1))
    name = cfg.stage.name
    resolver = Resolver(cfg)
    resolver.prefetch(name, int(cfg.jobs))
    entry = resolver.ensure(name, force=bool(cfg.cache.force))
    mod = stage_module(name)
    for path in registry.publish(mod, entry, cfg):
        log.info("[%s] wrote %s", name, path)
    return entry
