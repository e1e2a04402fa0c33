"""Sharing computed stages: cache entries to one tar archive and back.

``python -m pipeline cache export stage=<name> [overrides] --out FILE`` writes the entry
this checkout would use for that stage under those overrides, and every entry it was
computed from (its manifest's ``upstream``, and the points of a robustness map), to
``FILE`` (``.tar``, or compressed: ``.tar.gz``/``.tgz``, ``.tar.bz2``, ``.tar.xz``);
``--all`` exports every intact entry of the cache instead. The archive holds
:data:`INDEX` (the entries it carries, first) and ``<stage>/<key>/<file>`` for each
entry's ``manifest.json`` and the files it lists.

``python -m pipeline cache import FILE [cache.dir=DIR]`` checks every member's path and
type before it writes anything (an absolute path, ``..``, a link or a device refuses
the whole archive), then imports entry by entry as :class:`pipeline.engine.cache.Cache`
writes one: under the key's file lock, into a temporary folder beside the entry, and
renamed into place only once the folder holds exactly the files its manifest lists, at
the recorded sizes and hashes (and the manifest's recorded inputs hash to its key). A
tampered or partial entry is refused, naming it and the offending file, and nothing of
it is kept; an entry the cache already holds intact is skipped.

The hashes catch damage and edited files, not a forger who rewrites the manifest too:
entries hold torch checkpoints, so import archives only from people you trust.
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import tarfile
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.engine import cache as cache_mod
from pipeline.engine.cache import MANIFEST, Cache, Entry, check_entry

INDEX = "cache-archive.json"  # the archive's list of entries, its first member
FORMAT = 1
COMPRESSION = {".tar": "", ".tar.gz": "gz", ".tgz": "gz", ".tar.bz2": "bz2",
               ".tar.xz": "xz"}
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")  # a stage or key folder (no dot first)
_KEY_INPUTS = ("config", "upstream", "code", "versions")  # what the runner's keys hash
_CUT = (tarfile.TarError, EOFError, OSError)  # a cut-short or damaged archive's errors
try:  # the decompressors' own errors, when the module is there
    import zlib

    _CUT += (zlib.error,)
    import lzma

    _CUT += (lzma.LZMAError,)
except ImportError:  # pragma: no cover
    pass


class ShareError(Exception):
    """An export or an import that cannot go ahead at all (nothing was written)."""


@dataclass(frozen=True)
class Refusal:
    """An entry not exported or not imported, and why (one line naming the file)."""

    stage: str
    key: str
    reason: str

    def __str__(self) -> str:
        return f"{self.stage}/{self.key}: {self.reason}"


@dataclass
class ExportReport:
    """What :func:`export` wrote: the archive, its entries (upstream first), its size,
    and the damaged entries ``--all`` left out."""

    path: Path
    entries: list[Entry]
    size: int
    left_out: list[Refusal] = field(default_factory=list)


@dataclass
class ImportReport:
    """What :func:`import_archive` did with each entry of the archive."""

    imported: list[Entry] = field(default_factory=list)
    skipped: list[Entry] = field(default_factory=list)  # already in the cache, intact
    refused: list[Refusal] = field(default_factory=list)


# -- choosing entries -------------------------------------------------------------------
def dependencies(manifest: dict) -> list[tuple[str, str]]:
    """``(stage, key)`` of every entry an entry was computed from: its manifest's
    ``upstream`` and, for the robustness map, the stage keys of its points
    (``key_extra.points``)."""
    out = [(s, str(k)) for s, k in (manifest.get("upstream") or {}).items()]
    points = (manifest.get("key_extra") or {}).get("points") or {}
    for stages in points.values() if isinstance(points, dict) else ():
        if isinstance(stages, dict):
            out += [(s, str(k)) for s, k in stages.items()]
    return list(dict.fromkeys(out))


def closure(cache: Cache, roots: Iterable[tuple[str, str]]) -> list[Entry]:
    """The entries ``roots`` and every entry they depend on, upstream first.

    Raises :class:`ShareError` naming each one that is missing or damaged (and the
    entry that needs it)."""
    order: list[Entry] = []
    seen: set[tuple[str, str]] = set()
    problems: list[str] = []

    def visit(stage: str, key: str, needed_by: str | None) -> None:
        if (stage, key) in seen:
            return
        seen.add((stage, key))
        path = cache.entry_path(stage, key)
        reason = "not in the cache" if not path.exists() else check_entry(path, cache.hashes)
        if reason is not None:
            by = f" (needed by {needed_by})" if needed_by else ""
            problems.append(f"{stage}/{key}{by}: {reason}")
            return
        entry = Entry(stage, key, path)
        for dep in dependencies(entry.manifest):
            visit(*dep, f"{stage}/{key}")
        order.append(entry)

    for stage, key in roots:
        visit(stage, key, None)
    if problems:
        raise ShareError(f"cannot export from {cache.root}: " + "; ".join(problems))
    return order


def all_entries(cache: Cache) -> tuple[list[Entry], list[Refusal]]:
    """Every intact committed entry under the cache root (``<stage>/<key>/manifest.json``),
    an entry after those of its dependencies that the cache holds, and the damaged ones
    (left out)."""
    found = sorted(p.parent for p in cache.root.glob(f"*/*/{MANIFEST}")
                   if _NAME.fullmatch(p.parent.name) and _NAME.fullmatch(p.parent.parent.name))
    intact: dict[tuple[str, str], Entry] = {}
    damaged = []
    for path in found:
        stage, key = path.parent.name, path.name
        reason = check_entry(path, cache.hashes)
        if reason is None:
            intact[stage, key] = Entry(stage, key, path)
        else:
            damaged.append(Refusal(stage, key, reason))
    order: list[Entry] = []
    seen: set[tuple[str, str]] = set()

    def visit(k: tuple[str, str]) -> None:
        if k in seen or k not in intact:
            return
        seen.add(k)
        for dep in dependencies(intact[k].manifest):
            visit(dep)
        order.append(intact[k])

    for k in intact:
        visit(k)
    return order, damaged


# -- export -----------------------------------------------------------------------------
def compression(path: Path) -> str:
    """The tarfile compression of an archive named ``path`` ('' for a plain tar)."""
    name = path.name.lower()
    for suffix, mode in COMPRESSION.items():
        if name.endswith(suffix):
            return mode
    raise ShareError(f"{path}: name the archive .tar, .tar.gz, .tgz, .tar.bz2 or .tar.xz")


def _add_bytes(tar: tarfile.TarFile, name: str, data: bytes) -> None:
    info = tarfile.TarInfo(name)
    info.size, info.mtime, info.mode = len(data), int(time.time()), 0o644
    tar.addfile(info, io.BytesIO(data))


def _add_file(tar: tarfile.TarFile, name: str, path: Path) -> None:
    """Add a regular file as ``name``, without the owner's names and ids."""
    st = path.stat()
    info = tarfile.TarInfo(name)
    info.size, info.mtime, info.mode = st.st_size, int(st.st_mtime), 0o644
    with open(path, "rb") as f:
        tar.addfile(info, f)


def export(cache: Cache, entries: Sequence[Entry], out: Path,
           on_wait: Callable[[Entry], None] | None = None,
           left_out: Sequence[Refusal] = ()) -> ExportReport:
    """Write ``entries`` (with their manifests) to the archive ``out``.

    Each entry is read under its key's file lock, after its files are checked against
    its manifest (a damaged one raises :class:`ShareError`: no archive is written); the
    archive is written beside ``out`` and renamed to it when complete. ``on_wait(entry)``
    is called when another run holds an entry's lock (it is computing that key).
    """
    out = Path(out)
    mode = compression(out)
    if not entries:
        raise ShareError(f"no cache entries to export from {cache.root}")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    index = {"format": FORMAT, "created_unix_s": round(time.time(), 3),
             "entries": [{"stage": e.stage, "key": e.key} for e in entries]}
    try:
        with tarfile.open(tmp, f"w:{mode}" if mode else "w") as tar:
            _add_bytes(tar, INDEX, json.dumps(index, indent=2).encode())
            for e in entries:
                wait = None if on_wait is None else (lambda e=e: on_wait(e))
                with cache.locked(e.stage, e.key, wait):
                    reason = check_entry(e.path, hashes=True)
                    if reason is not None:
                        raise ShareError(f"cannot export {e.stage}/{e.key}: {reason}")
                    _add_file(tar, f"{e.stage}/{e.key}/{MANIFEST}", e.path / MANIFEST)
                    for name in sorted(e.manifest["files"]):
                        _add_file(tar, f"{e.stage}/{e.key}/{name}", e.path / name)
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)
    return ExportReport(out, list(entries), out.stat().st_size, list(left_out))


# -- import -----------------------------------------------------------------------------
def _read_members(tar: tarfile.TarFile) -> tuple[list[tarfile.TarInfo], str | None]:
    """The members of ``tar`` up to where it ends, and why it ended early (or None)."""
    members = []
    try:
        while (m := tar.next()) is not None:
            members.append(m)
    except _CUT as exc:
        return members, f"the archive ends early, {type(exc).__name__}: {exc}"
    return members, None


def unsafe(member: tarfile.TarInfo) -> str | None:
    """Why a member may not be written into a cache (its path or its type), or None."""
    name = member.name
    if name.startswith("/"):
        return "an absolute path"
    parts = name.split("/")
    if ".." in parts:
        return "a path with '..'"
    if member.issym() or member.islnk():
        return "a link"
    if member.ischr() or member.isblk() or member.isfifo():
        return "a device or pipe"
    if not (member.isreg() or member.isdir()):
        return "not a regular file"
    parts = [p for p in parts if p]  # a folder member ends with '/'
    if any(p == "." for p in parts) or "\\" in name or "\0" in name:
        return "not a plain relative path"
    if member.isreg() and name != INDEX and not (
            len(parts) >= 3 and _NAME.fullmatch(parts[0]) and _NAME.fullmatch(parts[1])):
        return "not a file of a <stage>/<key>/ entry"
    return None


def verify_folder(folder: Path, stage: str, key: str) -> str | None:
    """Why ``folder``, built from an archive, cannot be the entry ``stage/key`` (naming
    the file), or None: its manifest names that entry, it holds exactly the files the
    manifest lists with their recorded sizes and hashes, and, for an entry the runner
    wrote, the manifest's recorded inputs hash to ``key``."""
    manifest = cache_mod.read_manifest(folder)
    if isinstance(manifest, str):
        return (f"{MANIFEST} is missing from the archive" if manifest == f"no {MANIFEST}"
                else manifest)
    files = manifest["files"]
    if (manifest.get("stage"), manifest.get("key")) != (stage, key):
        return f"its {MANIFEST} is that of {manifest.get('stage')}/{manifest.get('key')}"
    present = {str(p.relative_to(folder)) for p in folder.rglob("*")
               if p.is_file() and p != folder / MANIFEST}
    missing, extra = sorted(set(files) - present), sorted(present - set(files))
    if missing:
        return f"{missing[0]} is missing from the archive"
    if extra:
        return f"{extra[0]} is not in its {MANIFEST}"
    reason = check_entry(folder, hashes=True)
    if reason is not None:
        return reason
    if all(k in manifest for k in _KEY_INPUTS):
        recorded = cache_mod.make_key(
            stage, dict(manifest["config"], **(manifest.get("key_extra") or {})),
            manifest["upstream"], manifest["code"], manifest["versions"])
        if recorded != key:
            return f"its {MANIFEST}'s recorded inputs hash to {recorded}, not to its key"
    return None


def _extract(tar: tarfile.TarFile, members: dict[str, tarfile.TarInfo], dest: Path) -> str | None:
    """Write ``members`` (relative name -> member) under ``dest``; why not, or None."""
    for name, member in members.items():
        target = dest / name
        if not target.resolve().is_relative_to(dest.resolve()):  # unsafe() let it through?
            return f"{name} lies outside the entry"
        target.parent.mkdir(parents=True, exist_ok=True)
        try:
            src = tar.extractfile(member)
            with src, open(target, "wb") as f:
                shutil.copyfileobj(src, f, 1 << 20)
        except _CUT as exc:
            if isinstance(exc, OSError) and exc.errno is not None:
                raise  # this filesystem's error (a full disk, say), not the archive's
            return f"{name} cannot be read from the archive ({type(exc).__name__}: {exc})"
    return None


def import_archive(cache: Cache, archive: Path,
                   on_wait: Callable[[str, str], None] | None = None) -> ImportReport:
    """Import the entries of ``archive`` into ``cache`` (see the module's docstring).

    Raises :class:`ShareError`, having written nothing, for an archive that cannot be
    read, has no :data:`INDEX`, or holds a member :func:`unsafe` refuses. ``on_wait(stage,
    key)`` is called when another run holds a key's lock.
    """
    archive = Path(archive)
    if not archive.is_file():
        raise ShareError(f"{archive}: no such file")
    try:
        tar = tarfile.open(archive, "r:*")
    except _CUT as exc:
        raise ShareError(f"{archive}: not a tar archive (plain, gzip, bzip2 or xz: "
                         f"{type(exc).__name__})") from None
    with tar:
        members, cut = _read_members(tar)
        for m in members:
            why = unsafe(m)
            if why is not None:
                raise ShareError(f"{archive}: refused member {m.name!r} ({why}); "
                                 "nothing imported")
        index = next((m for m in members if m.name == INDEX), None)
        if index is None:
            raise ShareError(f"{archive}: no {INDEX}, not an archive written by "
                             "`python -m pipeline cache export`" + (f"; {cut}" if cut else ""))
        try:
            listed = [(str(e["stage"]), str(e["key"]))
                      for e in json.loads(tar.extractfile(index).read())["entries"]]
        except (*_CUT, ValueError, KeyError, TypeError) as exc:
            raise ShareError(f"{archive}: unreadable {INDEX} ({type(exc).__name__})") from None
        groups: dict[tuple[str, str], dict[str, tarfile.TarInfo]] = {}
        twice: dict[tuple[str, str], str] = {}
        for m in members:
            if not m.isreg() or m.name == INDEX:
                continue
            stage, key, *rest = m.name.split("/")
            files = groups.setdefault((stage, key), {})
            name = "/".join(p for p in rest if p)
            if name in files:
                twice.setdefault((stage, key), name)
            files[name] = m
        report = ImportReport()
        for stage, key in [*listed, *(k for k in groups if k not in listed)]:
            if not (_NAME.fullmatch(stage) and _NAME.fullmatch(key)):
                report.refused.append(Refusal(stage, key, "not a stage/key name"))
            elif (stage, key) not in listed:
                report.refused.append(Refusal(stage, key, f"not listed in {INDEX}"))
            elif (stage, key) in twice:
                report.refused.append(Refusal(stage, key, f"{twice[stage, key]} is in the "
                                                          "archive twice"))
            elif (stage, key) not in groups:
                report.refused.append(Refusal(stage, key, "none of its files is in the archive"
                                              + (f" ({cut})" if cut else "")))
            else:
                _import_one(cache, tar, stage, key, groups[stage, key], report, cut, on_wait)
    return report


def _import_one(cache: Cache, tar: tarfile.TarFile, stage: str, key: str,
                files: dict[str, tarfile.TarInfo], report: ImportReport, cut: str | None,
                on_wait: Callable[[str, str], None] | None) -> None:
    """One entry, as :meth:`Cache.get_or_compute` writes one: under its key's lock, in a
    temporary folder beside it, renamed into place once verified."""
    final = cache.entry_path(stage, key)
    wait = None if on_wait is None else (lambda: on_wait(stage, key))
    with cache.locked(stage, key, wait):
        if final.exists() and check_entry(final, cache.hashes) is None:
            report.skipped.append(Entry(stage, key, final))
            return
        tmp = cache.temp_dir(stage, key)
        try:
            reason = _extract(tar, files, tmp) or verify_folder(tmp, stage, key)
            if reason is not None:
                if cut and "missing from the archive" in reason:
                    reason += f" ({cut})"
                report.refused.append(Refusal(stage, key, reason))
                return
            report.imported.append(Entry(stage, key, cache.commit(tmp, stage, key)))
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
