"""``python -m pipeline why stage=<name> [overrides]``: hit or miss in the cache for the
stage and every stage upstream of it, and for a miss why (:mod:`pipeline.engine.why`)."""

from __future__ import annotations

from pipeline.engine import why
from pipeline.engine.cache import ROOT
from pipeline.engine.runner import Resolver, stage_module


def report(resolver, stage: str) -> list[str]:
    """For ``stage`` and every stage upstream of it (upstream first): ``hit`` or ``miss``
    under the resolver's configuration, and for a miss why
    (:func:`pipeline.engine.why.explain`). Nothing is computed."""
    lines = []
    for name in [*resolver.upstream_closure(stage), stage]:
        key = resolver.key(name)
        if resolver.cache.lookup(name, key) is not None:
            lines.append(f"{name}: hit {key}")
            continue
        config, extra = resolver.inputs[name]
        ups = {u: resolver.key(u) for u in stage_module(name).upstream(resolver.cfg)}
        reason = why.explain(why.newest_manifest(resolver.cache.root / name, key),
                             dict(config, **extra), ups, resolver.code, resolver.versions_of(name))
        lines.append(f"{name}: miss {key}: {reason}")
    return lines


def cli(argv: list[str]) -> int:
    """``python -m pipeline why stage=X [overrides]``: print :func:`report`."""
    from hydra import compose, initialize_config_dir

    from pipeline.engine.config import register

    if not any(a.startswith("stage=") for a in argv) or {"-h", "--help"} & set(argv):
        print("usage: python -m pipeline why stage=<name> [overrides]\n\nFor the stage and "
              "each stage upstream of it: hit or miss in the cache, and for a miss what\n"
              "differs from that stage's newest cached entry (config, upstream, code, "
              "libraries).")
        return 0 if {"-h", "--help"} & set(argv) else 2
    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="config", overrides=argv)
    for line in report(Resolver(cfg), str(cfg.stage.name)):
        print(line)
    return 0
