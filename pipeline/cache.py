"""Content-addressed stage cache: ``<dir>/<stage>/<key>/`` with an atomic commit.

An entry holds ``run.mcap``, ``summary.parquet`` (per-step frame), ``episodes.parquet``,
checkpoints and ``manifest.json``. It is built in a temporary sibling directory and
renamed into place only when complete, so a stage killed at any moment leaves no entry.
A per-key file lock makes concurrent sweep jobs compute a key once: the second job waits
and then finds the entry. The MCAP log of a stage that fails is kept beside the entries
as ``<key>.failed.mcap``.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import shutil
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from filelock import FileLock

ROOT = Path(__file__).resolve().parent.parent
MANIFEST = "manifest.json"
# libraries whose version can change a result
LIBRARIES = ("numpy", "torch", "scipy", "numba", "pandas", "mcap")


def library_versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for lib in LIBRARIES:
        try:
            out[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            out[lib] = "absent"
    return out


def source_fingerprint(packages: Iterable[str] = ("madqn", "pipeline/stages")) -> str:
    """Hash of the code that computes results (figure code is not part of it)."""
    h = hashlib.sha256()
    for pkg in packages:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            h.update(str(path.relative_to(ROOT)).encode())
            h.update(path.read_bytes())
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


class Cache:
    """The stage cache rooted at ``root`` (``.cache`` by default)."""

    def __init__(self, root: str | os.PathLike = ".cache"):
        self.root = Path(root)

    def entry_path(self, stage: str, key: str) -> Path:
        return self.root / stage / key

    def lookup(self, stage: str, key: str) -> Entry | None:
        p = self.entry_path(stage, key)
        return Entry(stage, key, p) if (p / MANIFEST).exists() else None

    def get_or_compute(self, stage: str, key: str, compute: Callable[[Path], dict],
                       force: bool = False, manifest_extra: dict | None = None) -> Entry:
        """Return the entry for ``key``, running ``compute(tmpdir) -> manifest`` if needed.

        ``compute`` writes its files into the temporary directory it is given and returns
        a JSON-able dict that is stored in ``manifest.json``.
        """
        final = self.entry_path(stage, key)
        final.parent.mkdir(parents=True, exist_ok=True)
        with FileLock(str(final) + ".lock"):
            if not force and (final / MANIFEST).exists():
                return Entry(stage, key, final)
            tmp = Path(tempfile.mkdtemp(prefix=f".{key}.", dir=final.parent))
            try:
                t0 = time.time()
                manifest = dict(compute(tmp))
                manifest.update(manifest_extra or {})
                manifest.update(stage=stage, key=key, created_unix_s=t0,
                                compute_s=round(time.time() - t0, 3))
                # manifest last: its presence marks a complete entry
                (tmp / MANIFEST).write_text(json.dumps(manifest, indent=2, default=str))
                if final.exists():
                    trash = final.with_name(f".{key}.old.{os.getpid()}")
                    final.rename(trash)
                    shutil.rmtree(trash, ignore_errors=True)
                tmp.rename(final)
            except BaseException:
                # keep the log of a failed run (e.g. a robot lost mid-run) for inspection
                if (tmp / "run.mcap").exists():
                    (tmp / "run.mcap").replace(final.parent / f"{key}.failed.mcap")
                raise
            finally:
                if tmp.exists():
                    shutil.rmtree(tmp, ignore_errors=True)
        return Entry(stage, key, final)
