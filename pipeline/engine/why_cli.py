"""``python -m pipeline why stage=<name> [overrides] [--all]``: hit or miss in the cache for
the stage and every stage upstream of it, and for a miss why (:mod:`pipeline.engine.why`).

The overrides go through the run's own door (:func:`pipeline.engine.checked.compose_checked`):
what the run refuses, ``why`` refuses with the same line and exit status 2."""

from __future__ import annotations

import sys

from pipeline.engine import why
from pipeline.engine.runner import Resolver, stage_module

EXIT_INVALID = 2  # as python -m pipeline's
USAGE = """usage: python -m pipeline why stage=<name> [overrides] [--all]

For the stage and each stage upstream of it: hit or miss in the cache, and for a miss what
differs from that stage's newest cached entry (config, upstream, code, libraries); the
first {shown} reasons of each, or with --all every one. The overrides are checked as the
run checks them."""


def report(resolver, stage: str, shown: int | None = why.SHOWN) -> list[str]:
    """For ``stage`` and every stage upstream of it (upstream first): ``hit`` or ``miss``
    under the resolver's configuration, and for a miss why
    (:func:`pipeline.engine.why.explain`, ``shown`` reasons named; None: all). Nothing is
    computed."""
    lines = []
    for name in [*resolver.upstream_closure(stage), stage]:
        key = resolver.key(name)
        if resolver.cache.lookup(name, key) is not None:
            lines.append(f"{name}: hit {key}")
            continue
        config, extra = resolver.inputs[name]
        ups = {u: resolver.key(u) for u in stage_module(name).upstream(resolver.cfg)}
        reason = why.explain(why.newest_manifest(resolver.cache.root / name, key),
                             dict(config, **extra), ups, resolver.code, resolver.versions_of(name),
                             shown)
        lines.append(f"{name}: miss {key}: {reason}")
    return lines


def cli(argv: list[str]) -> int:
    """``python -m pipeline why stage=X [overrides] [--all]``: print :func:`report`; a bad
    input refused as the run refuses it (one line on stderr, exit 2)."""
    from madqn.validate import InvalidValue
    from pipeline.engine.checked import compose_checked

    flags = {a for a in argv if a.startswith("-")}
    if {"-h", "--help"} & flags:
        print(USAGE.format(shown=why.SHOWN))
        return 0
    unknown = sorted(flags - {"--all"})
    if unknown or not any(a.startswith("stage=") for a in argv):
        print(f"error: {unknown[0]}: not a flag of why (--all; --help)" if unknown else
              "error: stage: why needs stage=<name> (--help)", file=sys.stderr)
        return EXIT_INVALID
    try:
        cfg = compose_checked([a for a in argv if a not in flags])
    except InvalidValue as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    for line in report(Resolver(cfg), str(cfg.stage.name),
                       None if "--all" in flags else why.SHOWN):
        print(line)
    return 0
