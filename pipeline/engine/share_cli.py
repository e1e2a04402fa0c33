"""``python -m pipeline cache export|import ...``: the command line of
:mod:`pipeline.engine.share` (what it exports and imports, and how, is there)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TextIO

from pipeline.engine import cache as cache_mod
from pipeline.engine.cache import Cache, Entry
from pipeline.engine.share import (
    ImportReport,
    ShareError,
    all_entries,
    closure,
    export,
    import_archive,
)

USAGE = """\
python -m pipeline cache export stage=<name> [overrides] --out FILE
python -m pipeline cache export --all [cache.dir=DIR] --out FILE
python -m pipeline cache import FILE [cache.dir=DIR]"""


def compose(overrides: Sequence[str]):
    """The pipeline's config for Hydra ``overrides``, composed as the command line does."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.errors import HydraException

    from pipeline.engine.checked import composition_error
    from pipeline.engine.config import register

    register()
    with initialize_config_dir(config_dir=str(cache_mod.ROOT / "conf"), version_base="1.3"):
        try:
            return hydra_compose(config_name="config", overrides=list(overrides))
        except HydraException as exc:  # one line naming the key, as the run says it
            raise composition_error(exc) from None


def _mb(n: int) -> str:
    return f"{n / 1e6:.1f} MB"


def _entry_size(e: Entry) -> int:
    return sum(r["size"] for r in e.manifest["files"].values())


def _foreign(entries: Iterable[Entry]) -> int:
    """How many of ``entries`` were computed by other code or libraries than this
    checkout's (their keys are not the ones its runs ask for)."""
    code = cache_mod.source_fingerprint()

    def versions(e: Entry) -> dict:  # a stage's own libraries (MuJoCo's) are the installed ones
        own = {k: v for k, v in e.manifest.get("versions", {}).items()
               if k not in cache_mod.LIBRARIES and k != "python"}
        return {**cache_mod.library_versions(), **cache_mod.library_versions(own, base=False)}

    return sum(1 for e in entries if e.manifest.get("code") != code
               or e.manifest.get("versions") != versions(e))


def cli(argv: Sequence[str], out: TextIO | None = None, err: TextIO | None = None) -> int:
    """``python -m pipeline cache export|import ...``; the exit status (0 done, 1 an
    entry or the archive refused, 2 a bad command line or value). The summary goes to
    ``out``, errors and refusals to ``err`` (default stdout, stderr)."""
    out, err = out or sys.stdout, err or sys.stderr
    desc = ("Share computed stages: cache entries to one archive and back "
            "(docs/pipeline.md, \"Sharing computed stages\").")
    command, rest = (argv[0], list(argv[1:])) if argv else ("", [])
    if command not in ("export", "import"):
        print(f"usage:\n{USAGE}\n\n{desc}", file=out if command in ("-h", "--help") else err)
        return 0 if command in ("-h", "--help") else 2
    # one parser per command: overrides and options may come in any order
    parser = argparse.ArgumentParser(prog=f"python -m pipeline cache {command}",
                                     usage=USAGE.splitlines()[0 if command == "export" else 2],
                                     description=desc)
    if command == "export":
        parser.add_argument("--out", required=True, type=Path,
                            help="the archive: .tar, .tar.gz, .tgz, .tar.bz2 or .tar.xz")
        parser.add_argument("--all", action="store_true", help="every intact entry")
        parser.add_argument("overrides", nargs="*", help="stage=<name> and Hydra overrides")
    else:
        parser.add_argument("archive", type=Path)
        parser.add_argument("overrides", nargs="*", help="cache.dir=DIR")
    args = parser.parse_intermixed_args(rest)

    from madqn.validate import InvalidValue
    from pipeline.engine.checked import compose_checked

    staged = any(o.startswith("stage=") for o in args.overrides)
    if command == "export" and args.all == staged:
        parser.error("name one stage (stage=<name>) or --all")
    try:
        # a stage's entry: the overrides checked as the run checks them (pipeline.engine.checked)
        cfg = compose_checked(args.overrides) if staged else compose(args.overrides)
        cache = Cache(cfg.cache.dir)
        if command == "import":
            return _print_import(cache, import_archive(
                cache, args.archive, lambda s, k: print(f"waiting: another run holds {s}/{k}",
                                                        file=err)), args.archive, out, err)
        if args.all:
            entries, left_out = all_entries(cache)
        else:
            from pipeline.engine.runner import Resolver

            name, key = cfg.stage.name, Resolver(cfg).key(cfg.stage.name)
            if not cache.entry_path(name, key).exists():
                over = " ".join(args.overrides)
                raise ShareError(f"{cache.root} holds no entry {name}/{key} (the stage under "
                                 f"these overrides with this checkout's code): compute it "
                                 f"first, python -m pipeline {over}; or --all exports every "
                                 "entry the cache holds")
            entries, left_out = closure(cache, [(name, key)]), []
        report = export(cache, entries, args.out, left_out=left_out,
                        on_wait=lambda e: print(f"waiting: another run is computing "
                                                f"{e.stage}/{e.key}", file=err))
    except InvalidValue as exc:
        print(f"error: {exc}", file=err)
        return 2
    except ShareError as exc:
        print(f"error: {exc}", file=err)
        return 1
    except Exception as exc:  # a bad override: Hydra's message, without the traceback
        if type(exc).__module__.split(".")[0] not in ("hydra", "omegaconf"):
            raise
        print(f"error: {exc}", file=err)
        return 2
    for e in report.entries:
        print(f"  {e.stage}/{e.key}  {len(e.manifest['files']) + 1} files  "
              f"{_mb(_entry_size(e))}", file=out)
    for r in report.left_out:
        print(f"  left out {r} (damaged)", file=out)
    print(f"exported {len(report.entries)} entries from {cache.root} to {report.path} "
          f"({_mb(report.size)})", file=out)
    return 0


def _print_import(cache: Cache, report: ImportReport, archive: Path, out: TextIO,
                  err: TextIO) -> int:
    """The import's summary; its exit status (1 if an entry was refused)."""
    for e in report.imported:
        print(f"  imported {e.stage}/{e.key}", file=out)
    for e in report.skipped:
        print(f"  skipped {e.stage}/{e.key} (already in the cache)", file=out)
    for r in report.refused:
        print(f"  refused {r}", file=err)
    n = len(report.imported) + len(report.skipped) + len(report.refused)
    print(f"imported {len(report.imported)}, skipped {len(report.skipped)}, refused "
          f"{len(report.refused)} of {n} entries from {archive} into {cache.root}", file=out)
    if foreign := _foreign(report.imported):
        print(f"note: {foreign} of them were computed by other code or library versions "
              "than this checkout's, so its runs ask for other keys", file=out)
    return 1 if report.refused else 0
