"""Where published figures and tables go, and the provenance stamped on each of them.

Only the committed default configuration writes ``figures/`` (the files the README shows
and git tracks). Any other configuration (``profile=smoke``, an override that changes a
result) writes ``figures/runs/<profile>-<config hash>/``, which git ignores, unless
``figures.out_dir`` names another directory explicitly. Every published table and figure
records the profile and the config hash it came from: a footer line in ``results.md``,
a comment in ``results.tex``, ``profile`` and ``config_hash`` columns in ``results.csv``,
text chunks in the PNGs and the Info dictionary (``Subject``, ``Keywords``) of the PDFs.
The footer, comment and metadata also carry the sha256 of the file's own content (not the
cache key, which moves with any change to the code): a published file changes only when
its content does, so a diff in a tracked output means a result moved.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import re
import shutil
import subprocess
from functools import lru_cache
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from pipeline.engine.cache import ROOT

DEFAULT_OUT = "figures"  # the committed results; FiguresConf.out_dir's default
RUNS = "runs"  # figures/runs/: outputs of non-default configurations (git-ignored)
# keys that never change a published number (where things run and are written)
NOT_RESULTS = ("stage", "cache", "jobs", "threads", "hydra", "figures", "plant.host",
               "plant.port", "plant.token", "plant.connect_timeout_s", "plant.read_timeout_s")


def config_hash(cfg: DictConfig) -> str:
    """12 hex digits of the resolved config, without the keys in :data:`NOT_RESULTS`."""
    full = OmegaConf.to_container(cfg, resolve=True)
    for key in NOT_RESULTS:
        head, _, tail = key.partition(".")
        if tail and isinstance(full.get(head), dict):
            full[head].pop(tail, None)
        elif not tail:
            full.pop(head, None)
    blob = json.dumps(full, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def _compose_default() -> DictConfig:
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from pipeline.engine.config import register

    register()
    if GlobalHydra.instance().is_initialized():  # inside ``python -m pipeline``
        return compose(config_name="config")
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose(config_name="config")


@lru_cache(maxsize=1)
def default_hash() -> str:
    """:func:`config_hash` of the committed default configuration (``conf/`` as is)."""
    return config_hash(_compose_default())


def profile_name(cfg: DictConfig) -> str:
    """The ``profile`` group choice of this run (``paper``, ``smoke``), or ``custom``."""
    from hydra.core.hydra_config import HydraConfig

    if HydraConfig.initialized():
        return str(HydraConfig.get().runtime.choices.get("profile", "custom"))
    choices = OmegaConf.select(cfg, "hydra.runtime.choices", default=None)
    return str(choices.get("profile", "custom")) if choices else "custom"


def is_default(cfg: DictConfig) -> bool:
    return config_hash(cfg) == default_hash()


def output_dir(cfg: DictConfig) -> Path:
    """The directory a publishing stage writes to (see the module docstring)."""
    out = Path(cfg.figures.out_dir)
    if out != Path(DEFAULT_OUT) or is_default(cfg):
        return out
    return Path(DEFAULT_OUT) / RUNS / f"{profile_name(cfg)}-{config_hash(cfg)}"


def provenance(cfg: DictConfig, key: str = "") -> dict[str, str]:
    """The facts stamped on every output: profile, config hash and the entry's key."""
    return {"profile": profile_name(cfg), "config_hash": config_hash(cfg), "cache_key": key}


# the default run's per-seed values, the committed re-derivable record of the results
# (and beside it, untracked, this host's measured-compute lines: pipeline.results.tables)
RESULTS_DIR = Path("data") / "results"
PER_SEED = "per_seed.csv"
HOST_PER_SEED = "host_per_seed.csv"


def publish(entry, cfg: DictConfig) -> list[Path]:
    """Copy a figures/tables cache entry's files to :func:`output_dir`, each stamped; the
    default run's ``per_seed.csv`` goes to ``data/results/`` (what ``python -m
    pipeline.results.rederive`` reads by default)."""
    out = output_dir(cfg)
    out.mkdir(parents=True, exist_ok=True)
    stamp = provenance(cfg, entry.key)
    written = []
    for name in entry.manifest["meta"]["files"]:
        dst = out / name
        if name in (PER_SEED, HOST_PER_SEED) and out == Path(DEFAULT_OUT):
            RESULTS_DIR.mkdir(parents=True, exist_ok=True)
            dst = RESULTS_DIR / name
        written.append(stamp_file(entry.path / name, dst, stamp))
    return written


def stamp_line(stamp: dict[str, str]) -> str:
    return (f"profile {stamp['profile']}, config hash {stamp['config_hash']}, "
            f"content sha256 {stamp.get('content', '')}")


def content_hash(data: bytes) -> str:
    """12 hex digits of a file's unstamped bytes: the stamp that moves only with them."""
    return hashlib.sha256(data).hexdigest()[:12]


def stamp_file(src: Path, dst: Path, stamp: dict[str, str]) -> Path:
    """Copy ``src`` to ``dst`` with the provenance recorded in a way its format keeps
    (``stamp``'s profile and config hash, and the sha256 of ``src``'s content)."""
    stamp = {**stamp, "content": content_hash(src.read_bytes())}
    suffix = src.suffix.lower()
    if suffix == ".md":
        footer = f"\n\n_Generated with {stamp_line(stamp)}._\n"
        dst.write_text(src.read_text().rstrip("\n") + footer)
    elif suffix == ".tex":
        dst.write_text(f"% generated with {stamp_line(stamp)}\n" + src.read_text())
    elif suffix == ".csv":
        _stamp_csv(src, dst, stamp)
    elif suffix == ".png":
        _stamp_png(src, dst, stamp)
    elif suffix == ".pdf":
        dst.write_bytes(stamp_pdf(src.read_bytes(), stamp))
    else:
        shutil.copy2(src, dst)
    return dst


def _stamp_csv(src: Path, dst: Path, stamp: dict[str, str]) -> None:
    rows = list(csv.reader(io.StringIO(src.read_text(), newline="")))
    buf = io.StringIO(newline="")
    writer = csv.writer(buf, lineterminator="\n")
    for i, row in enumerate(rows):
        writer.writerow(row + (["profile", "config_hash"] if i == 0
                               else [stamp["profile"], stamp["config_hash"]]))
    dst.write_text(buf.getvalue())


def _stamp_png(src: Path, dst: Path, stamp: dict[str, str]) -> None:
    from PIL import Image, PngImagePlugin

    with Image.open(src) as im:
        im.load()  # text chunks after the image data too
        info = PngImagePlugin.PngInfo()
        for k, v in im.text.items():
            info.add_text(k, v)
        info.add_text("Comment", f"generated with {stamp_line(stamp)}")
        for k in ("profile", "config_hash"):
            info.add_text(k, stamp[k])
        im.save(dst, pnginfo=info, dpi=im.info.get("dpi", (200, 200)))


def _pdf_text(text: str) -> str:
    return "(" + text.replace("\\", r"\\").replace("(", r"\(").replace(")", r"\)") + ")"


def stamp_pdf(data: bytes, stamp: dict[str, str]) -> bytes:
    """Append an incremental update whose Info dictionary carries the provenance.

    Readers take the last trailer, so ``Subject`` and ``Keywords`` show the stamp while
    the original file stays byte for byte in front of it. Needs a classic xref table
    (matplotlib writes one); other files are returned unchanged.
    """
    start = data.rfind(b"startxref")
    trailer_at = data.rfind(b"trailer", 0, start)
    if start < 0 or trailer_at < 0:
        return data
    prev = int(data[start + len(b"startxref"):].split()[0])
    trailer = data[trailer_at:start].decode("latin-1")
    size = re.search(r"/Size\s+(\d+)", trailer)
    root = re.search(r"/Root\s+(\d+\s+\d+\s+R)", trailer)
    if size is None or root is None:
        return data
    n = int(size.group(1))
    body = data if data.endswith(b"\n") else data + b"\n"
    keywords = f"profile={stamp['profile']} config_hash={stamp['config_hash']}"
    info = (f"{n} 0 obj\n<< /Producer (madqn pipeline) /Subject {_pdf_text(stamp_line(stamp))} "
            f"/Keywords {_pdf_text(keywords)} >>\nendobj\n").encode("latin-1")
    xref_at = len(body) + len(info)
    xref = f"xref\n{n} 1\n{len(body):010d} 00000 n \n".encode("latin-1")
    tail = (f"trailer\n<< /Size {n + 1} /Root {root.group(1)} /Info {n} 0 R /Prev {prev} >>\n"
            f"startxref\n{xref_at}\n%%EOF\n").encode("latin-1")
    return body + info + xref + tail


# -- what ran: the commit and the code or config changes on top of it ------------------
# what a run writes into the checkout: its outputs, never local changes of what ran
OUTPUT_PATHS = (f"{DEFAULT_OUT}/", f"{RESULTS_DIR.as_posix()}/")


def _git(root: Path, *args: str) -> str | None:
    """``git args`` in ``root``, its stdout, or None where git fails."""
    try:
        out = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True,
                             timeout=20)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout if out.returncode == 0 else None


def local_changes(root: Path = ROOT) -> list[str]:
    """The checkout's changed, deleted or new (not ignored) files against HEAD, outside
    the run's outputs (:data:`OUTPUT_PATHS`), sorted."""
    status = _git(root, "status", "--porcelain", "-z", "--untracked-files=all")
    entries = (status or "").split("\0")
    paths, skip = [], False
    for item in entries:
        if skip or len(item) < 4:  # a rename's second field is its old path
            skip = False
            continue
        skip = item[0] in "RC"
        paths.append(item[3:])
    return sorted(p for p in paths if not p.startswith(OUTPUT_PATHS))


def changes_hash(paths: list[str], root: Path = ROOT) -> str:
    """12 hex digits of the changed files' contents (a deleted file hashes as missing)."""
    h = hashlib.sha256()
    for rel in paths:
        f = root / rel
        h.update(rel.encode() + b"\0")
        h.update(f.read_bytes() if f.is_file() else b"<missing>")
    return h.hexdigest()[:12]


def commit_note(root: Path = ROOT, shown: int = 5) -> str:
    """What ran: ``<commit>``, or ``<commit> + local changes to <files> (sha256 <hash>)``
    naming what differs from it outside the run's own outputs; ``unknown (no git
    checkout)`` outside git."""
    head = (_git(root, "rev-parse", "--short", "HEAD") or "").strip()
    if not head:
        return "unknown (no git checkout)"
    changed = local_changes(root)
    if not changed:
        return head
    names = ", ".join(changed[:shown]) + (f" and {len(changed) - shown} more"
                                           if len(changed) > shown else "")
    return f"{head} + local changes to {names} (sha256 {changes_hash(changed, root)})"
