"""Content-addressed stage cache: ``<dir>/<stage>/<key>/`` with an atomic commit.

An entry holds ``run.mcap``, ``summary.parquet`` (per-step frame), ``episodes.parquet``,
checkpoints and ``manifest.json``. It is built in a temporary sibling directory and
renamed into place only when complete, so a stage killed at any moment leaves no entry.
A per-key file lock makes concurrent sweep jobs compute a key once: the second job waits
and then finds the entry. The MCAP log of a stage that fails is kept beside the entries
as ``<key>.failed.mcap``.

The manifest records each file's size and blake2b hash; every hit is verified against
it (a missing, truncated or altered file, or an unreadable manifest, is not a hit: the
entry is recomputed after a one-line warning naming it). Temporary folders left by
killed runs are removed once they are older than :data:`STALE_AFTER_S` and their key is
not locked.
"""

from __future__ import annotations

import ast
import hashlib
import json
import logging
import os
import platform
import shutil
import tempfile
import time
from collections.abc import Callable, Iterable
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from filelock import FileLock, Timeout

ROOT = Path(__file__).resolve().parents[2]
MANIFEST = "manifest.json"
# libraries whose version can change a result
LIBRARIES = ("numpy", "torch", "scipy", "numba", "pandas", "mcap")
STALE_AFTER_S = 600.0  # a temporary folder this old whose key is not locked is a dead run's
_CHUNK = 1 << 20
log = logging.getLogger("pipeline")


def library_versions(libraries: Iterable[str] = LIBRARIES, base: bool = True) -> dict[str, str]:
    """The versions of ``libraries`` (and, with ``base``, of Python)."""
    out = {"python": platform.python_version()} if base else {}
    for lib in libraries:
        try:
            out[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            out[lib] = "absent"
    return out


def code_digest(source: str) -> bytes:
    """What a Python source computes, as bytes: its syntax tree without docstrings (and
    so without comments and layout), so that a typo fixed in either changes no key."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
                and body and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree, include_attributes=False).encode()


# the code that computes results: the library, the stages, and the engine's stage context
# and plant factories (what every stage runs its conditions through)
RESULT_CODE = ("madqn", "pipeline/stages", "pipeline/engine/context.py",
               "pipeline/engine/plants.py")


def source_fingerprint(packages: Iterable[str] = RESULT_CODE) -> str:
    """Hash of the code that computes results (figure code is not part of it): every
    ``.py`` file under each of ``packages``, folders or single files (root-relative), by
    :func:`code_digest` (docstrings and comments do not count)."""
    h = hashlib.sha256()
    for pkg in packages:
        top = ROOT / pkg
        if not top.exists():
            raise FileNotFoundError(f"source_fingerprint: no {top}")
        for path in [top] if top.is_file() else sorted(top.rglob("*.py")):
            h.update(str(path.relative_to(ROOT)).encode())
            h.update(code_digest(path.read_text()))
    return h.hexdigest()[:16]


def make_key(stage: str, config: dict, upstream: dict[str, str], code: str,
             versions: dict[str, str]) -> str:
    """Stable hash of everything that determines a stage's output."""
    blob = json.dumps({"stage": stage, "config": config, "upstream": upstream, "code": code,
                       "versions": versions}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


@dataclass(frozen=True)
class Entry:
    """A committed cache entry."""

    stage: str
    key: str
    path: Path

    @property
    def manifest(self) -> dict:
        return json.loads((self.path / MANIFEST).read_text())

    def file(self, name: str) -> Path:
        p = self.path / name
        if not p.exists():
            raise FileNotFoundError(f"cache entry {self.path} has no {name}")
        return p


def file_hash(path: Path) -> str:
    """blake2b (16 bytes, hex) of a file's content."""
    h = hashlib.blake2b(digest_size=16)
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            h.update(chunk)
    return h.hexdigest()


def file_records(folder: Path) -> dict[str, dict]:
    """``{relative path: {"size": bytes, "blake2b": hex}}`` of every file under ``folder``."""
    return {str(p.relative_to(folder)): {"size": p.stat().st_size, "blake2b": file_hash(p)}
            for p in sorted(folder.rglob("*")) if p.is_file() and p.name != MANIFEST}


def read_manifest(path: Path) -> dict | str:
    """The manifest of the entry folder ``path`` (with a ``files`` mapping), or why it
    cannot be read (one line)."""
    try:
        manifest = json.loads((path / MANIFEST).read_text())
    except FileNotFoundError:
        return f"no {MANIFEST}"
    except (OSError, ValueError) as exc:
        return f"unreadable {MANIFEST} ({type(exc).__name__})"
    files = manifest.get("files") if isinstance(manifest, dict) else None
    return manifest if isinstance(files, dict) else f"{MANIFEST} lists no files"


def check_entry(path: Path, hashes: bool = True) -> str | None:
    """Why the entry at ``path`` cannot be used (one line), or None if it is intact.

    Sizes are always compared with the manifest; ``hashes`` also compares the content.
    """
    manifest = read_manifest(path)
    if isinstance(manifest, str):
        return manifest
    for name, rec in manifest["files"].items():
        p = path / name
        if not p.is_file():
            return f"{name} is missing"
        if p.stat().st_size != rec.get("size"):
            return f"{name} has {p.stat().st_size} bytes, the manifest says {rec.get('size')}"
        if hashes and file_hash(p) != rec.get("blake2b"):
            return f"{name} differs from its recorded hash"
    return None


@contextmanager
def _locked(lock: FileLock, on_wait: Callable[[], None] | None):
    """Hold ``lock``; ``on_wait()`` first if another process holds it."""
    try:
        lock.acquire(timeout=0)
    except Timeout:
        if on_wait is not None:
            on_wait()
        lock.acquire()
    try:
        yield
    finally:
        lock.release()


class Cache:
    """The stage cache rooted at ``root`` (``.cache`` by default)."""

    def __init__(self, root: str | os.PathLike = ".cache", hashes: bool = True):
        self.root = Path(root)
        self.hashes = hashes  # verify content on a hit, not only sizes
        self._intact: set[Path] = set()  # entries verified by this process
        self._warned: set[Path] = set()

    def entry_path(self, stage: str, key: str) -> Path:
        return self.root / stage / key

    @contextmanager
    def locked(self, stage: str, key: str, on_wait: Callable[[], None] | None = None):
        """Hold the key's file lock ``<root>/<stage>/<key>.lock`` (``on_wait()`` first if
        another process holds it): whoever looks an entry up and writes it holds it."""
        final = self.entry_path(stage, key)
        final.parent.mkdir(parents=True, exist_ok=True)
        with _locked(FileLock(str(final) + ".lock"), on_wait):
            yield

    def temp_dir(self, stage: str, key: str) -> Path:
        """A new temporary folder ``<root>/<stage>/.<key>.*`` to build an entry in: on the
        entry's filesystem (so that :meth:`commit` is a rename) and swept by
        :meth:`sweep_stale` if its writer dies."""
        return Path(tempfile.mkdtemp(prefix=f".{key}.", dir=self.root / stage))

    def commit(self, tmp: Path, stage: str, key: str) -> Path:
        """Rename the complete folder ``tmp`` (from :meth:`temp_dir`) into place as the
        entry of ``key``, replacing an entry there; the caller holds the key's lock."""
        final = self.entry_path(stage, key)
        if final.exists():
            trash = final.with_name(f".{key}.old.{os.getpid()}")
            final.rename(trash)
            shutil.rmtree(trash, ignore_errors=True)
        tmp.rename(final)
        self._intact.add(final)
        return final

    def verify(self, path: Path) -> bool:
        """True if the entry at ``path`` is intact; a damaged one is warned about once."""
        if path in self._intact:
            return True
        if not path.exists():
            return False
        reason = check_entry(path, self.hashes)
        if reason is None:
            self._intact.add(path)
            return True
        if path not in self._warned:
            self._warned.add(path)
            log.warning("cache entry %s is damaged (%s); recomputing it", path, reason)
        return False

    def lookup(self, stage: str, key: str) -> Entry | None:
        p = self.entry_path(stage, key)
        return Entry(stage, key, p) if self.verify(p) else None

    def sweep_stale(self, stage: str, own_key: str | None = None,
                    max_age_s: float = STALE_AFTER_S) -> list[Path]:
        """Remove temporary folders of killed runs under ``<root>/<stage>``; returns them.

        A folder goes when it is older than ``max_age_s`` and its key's lock is free (or
        is ``own_key``, whose lock the caller holds).
        """
        removed = []
        folder = self.root / stage
        now = time.time()
        for p in folder.glob(".*") if folder.is_dir() else []:
            if not p.is_dir() or now - p.stat().st_mtime < max_age_s:
                continue
            key = p.name[1:].split(".", 1)[0]
            if key != own_key:
                try:
                    FileLock(str(folder / key) + ".lock", timeout=0).acquire().lock.release()
                except Timeout:
                    continue  # a run is computing this key right now
            shutil.rmtree(p, ignore_errors=True)
            log.info("removed the stale temporary folder %s", p)
            removed.append(p)
        return removed

    def get_or_compute(self, stage: str, key: str, compute: Callable[[Path], dict],
                       force: bool = False, manifest_extra: dict | None = None,
                       on_wait: Callable[[], None] | None = None) -> Entry:
        """Return the entry for ``key``, running ``compute(tmpdir) -> manifest`` if needed.

        ``compute`` writes its files into the temporary directory it is given and returns
        a JSON-able dict that is stored in ``manifest.json``. ``on_wait()`` is called when
        another process holds the key's lock (it is computing it): this one then waits
        and, unless ``force``, reads the entry that one commits.
        """
        final = self.entry_path(stage, key)
        with self.locked(stage, key, on_wait):
            if not force and self.verify(final):
                return Entry(stage, key, final)
            self.sweep_stale(stage, own_key=key)
            tmp = self.temp_dir(stage, key)
            try:
                t0 = time.time()
                manifest = dict(compute(tmp))
                manifest.update(manifest_extra or {})
                manifest.update(stage=stage, key=key, created_unix_s=t0,
                                compute_s=round(time.time() - t0, 3), files=file_records(tmp))
                # manifest last: its presence marks a complete entry
                (tmp / MANIFEST).write_text(json.dumps(manifest, indent=2, default=str))
                self.commit(tmp, stage, key)
            except BaseException:
                # keep the log of a failed run (e.g. a robot lost mid-run) for inspection
                if (tmp / "run.mcap").exists():
                    (tmp / "run.mcap").replace(final.parent / f"{key}.failed.mcap")
                raise
            finally:
                if tmp.exists():
                    shutil.rmtree(tmp, ignore_errors=True)
        return Entry(stage, key, final)
