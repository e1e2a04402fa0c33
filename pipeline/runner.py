"""Resolve a stage and its upstream stages through the cache, computing what is missing.

A stage module in ``pipeline/stages`` declares ``CONFIG`` (the config keys its result
depends on), ``upstream(cfg)`` (the stages it reads) and ``compute(ctx) -> meta``. The
cache key of a stage hashes its name, those config keys (resolved, volatile keys
removed), the keys of its upstream stages, a fingerprint of the code and the library
versions, so a changed parameter recomputes only what depends on it.
"""

from __future__ import annotations

import importlib
import logging
import time
from types import ModuleType

from omegaconf import DictConfig, OmegaConf

from pipeline import cache as cache_mod
from pipeline.config import STAGE_NAMES

log = logging.getLogger("pipeline")

# keys that never change a result: where a remote robot listens, how long to wait for it
VOLATILE = ("plant.host", "plant.port", "plant.token", "plant.connect_timeout_s",
            "plant.read_timeout_s", "cache", "threads", "stage", "hydra")


def stage_module(name: str) -> ModuleType:
    if name not in STAGE_NAMES:
        raise ValueError(f"unknown stage {name!r}; valid names: {', '.join(STAGE_NAMES)}")
    return importlib.import_module(f"pipeline.stages.{name}")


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


class Resolver:
    """Computes stage entries for one configuration, memoised within the process."""

    def __init__(self, cfg: DictConfig):
        self.cfg = cfg
        self.cache = cache_mod.Cache(cfg.cache.dir)
        self.code = cache_mod.source_fingerprint()
        self.versions = cache_mod.library_versions()
        self.entries: dict[str, cache_mod.Entry] = {}

    def key(self, name: str) -> tuple[str, dict[str, cache_mod.Entry]]:
        mod = stage_module(name)
        ups = {u: self.ensure(u) for u in mod.upstream(self.cfg)}
        extra = mod.key_extra(self.cfg) if hasattr(mod, "key_extra") else {}
        config = dict(config_slice(self.cfg, mod.CONFIG), **extra)
        key = cache_mod.make_key(name, config, {u: e.key for u, e in ups.items()},
                                 self.code, self.versions)
        return key, ups

    def ensure(self, name: str, force: bool = False) -> cache_mod.Entry:
        if name in self.entries and not force:
            return self.entries[name]
        from pipeline.stages.common import StageContext

        mod = stage_module(name)
        key, ups = self.key(name)
        hit = None if force else self.cache.lookup(name, key)
        if hit is not None:
            log.info("[%s] cached %s", name, key)
            self.entries[name] = hit
            return hit
        log.info("[%s] computing %s", name, key)
        t0 = time.time()

        def compute(tmp):
            ctx = StageContext(name=name, cfg=self.cfg, workdir=tmp, upstream=ups, key=key,
                               config=config_slice(self.cfg, mod.CONFIG))
            meta = mod.compute(ctx)
            return ctx.finish(meta)

        entry = self.cache.get_or_compute(name, key, compute, force=force,
                                          manifest_extra={"versions": self.versions,
                                                          "code": self.code})
        log.info("[%s] done in %.1f s -> %s", name, time.time() - t0, entry.path)
        self.entries[name] = entry
        return entry


def run(cfg: DictConfig) -> cache_mod.Entry:
    """Run ``cfg.stage.name`` (and upstream stages as needed)."""
    import torch

    torch.set_num_threads(int(cfg.threads))
    name = cfg.stage.name
    entry = Resolver(cfg).ensure(name, force=bool(cfg.cache.force))
    mod = stage_module(name)
    if hasattr(mod, "publish"):
        for path in mod.publish(entry, cfg):
            log.info("[%s] wrote %s", name, path)
    return entry
