"""Reading what the report page shows, and writing it: ``index.html`` beside the tables.

:func:`publish_report` is what the ``report`` and ``all`` stages call after publishing
their files: it reads the written tables and figures of the output directory
(:func:`pipeline.results.provenance.output_dir`), the deviations, the robustness map of
``figures.out_dir`` (a separate run, when present) and the provenance of the run (the
cache entries and their MCAP logs, or the recorded files), and writes the page built by
:func:`pipeline.results.report.build_page` into that directory.

``python -m pipeline.results.report_io [FOLDER]`` rebuilds the page of a published
folder (``figures/`` by default) from its files alone, with the provenance they record.
"""

from __future__ import annotations

import base64
import datetime as dt
import hashlib
import json
import platform
import subprocess
import sys
from pathlib import Path

import pandas as pd
import yaml

from pipeline.engine.cache import MANIFEST, ROOT
from pipeline.results import seed_outliers
from pipeline.results.report import build_page
from pipeline.results.report_assets import FIGURE_FILES

PAGE = "index.html"
ROBUSTNESS_PROFILE = ROOT / "conf" / "profile" / "robustness.yaml"


def data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _utc(unix_s: float | None) -> str:
    if not unix_s:
        return ""
    return dt.datetime.fromtimestamp(float(unix_s), dt.UTC).strftime("%Y-%m-%d %H:%M UTC")


def _rel(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def _git(*args: str) -> str:
    try:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                             timeout=20)
    except (OSError, subprocess.SubprocessError):
        return ""
    return out.stdout.strip() if out.returncode == 0 else ""


def git_commit() -> str:
    """The checkout's commit and its local changes outside the run's outputs
    (:func:`pipeline.results.provenance.commit_note`)."""
    from pipeline.results.provenance import commit_note

    return commit_note(ROOT)


def file_commit(path: Path) -> tuple[str, str]:
    """The last commit of a tracked, unchanged file and its date (('', '') otherwise)."""
    rel = _rel(path)
    if not _git("ls-files", rel) or _git("status", "--porcelain", "--", rel):
        return "", ""
    found = _git("log", "-1", "--format=%h %cs", "--", rel).split()
    return (found[0], found[1]) if len(found) == 2 else ("", "")


def host() -> str:
    cpu = platform.processor()
    try:
        cpu = next((line.split(":", 1)[1].strip() for line in
                    Path("/proc/cpuinfo").read_text().splitlines()
                    if line.startswith("model name")), cpu)
    except OSError:
        pass
    return f"{platform.node()} ({platform.system()} {platform.machine()}, {cpu})"


def _png_text(path: Path) -> dict[str, str]:
    from PIL import Image

    try:
        with Image.open(path) as im:
            im.load()
            return dict(im.text)
    except (OSError, ValueError):
        return {}


def _tables(folder: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    read = {"keep_default_na": False, "na_values": [""]}
    return pd.read_csv(folder / "results.csv", **read), pd.read_csv(folder / "claims.csv", **read)


def deviations(path: Path = ROOT / "data" / "paper" / "deviations.yaml") -> list[dict]:
    return list(yaml.safe_load(path.read_text()) or []) if path.exists() else []


def robustness_inputs(folder: Path) -> tuple[pd.DataFrame | None, str | None, dict]:
    """The map's table, reading and what the files record of the run that made them."""
    csv, md, fig = (folder / n for n in ("robustness.csv", "robustness.md",
                                         "fig_robustness.png"))
    if not csv.exists():
        return None, None, {}
    stamp = _png_text(fig) if fig.exists() else {}
    commit, date = file_commit(csv)
    prov = {"files": f"{_rel(csv)}" + (f", {_rel(md)}" if md.exists() else ""),
            "commit": (f"{commit} ({date}), the commit that last changed robustness.csv"
                       if commit else f"not committed: written {_utc(csv.stat().st_mtime)}"),
            "profile and config hash": (f"{stamp['profile']}, {stamp['config_hash']}"
                                        if "config_hash" in stamp else "not recorded")}
    profile = _git("show", f"{commit}:{_rel(ROBUSTNESS_PROFILE)}") if commit else ""
    if not profile and ROBUSTNESS_PROFILE.exists():
        profile = ROBUSTNESS_PROFILE.read_text()
    if profile:
        prov["seeds and sizes"] = ("not recorded in the files; make robustness runs "
                                   f"profile=robustness, at {commit or 'this checkout'}: "
                                   + profile_sizes(yaml.safe_load(profile) or {}))
    return (pd.read_csv(csv), md.read_text() if md.exists() else None, prov)


def profile_sizes(p: dict) -> str:
    """A profile's seeds and sizes in words (conf/profile/*.yaml)."""
    def get(*keys):
        node = p
        for k in keys:
            node = node.get(k, {}) if isinstance(node, dict) else {}
        return node if node != {} else "default"

    return (f"{get('seeds')} seeds; sim_train {get('sim_train', 'episodes')} and hw_train "
            f"{get('hw_train', 'episodes')} episodes; paths "
            f"{get('trajectory', 'paths', 'circle', 'loops')} loop; payload "
            f"{get('payload', 'episodes')} episodes per mass; foam "
            f"{get('foam', 'repeats')} repeat(s); collision {get('collision', 'duration_s')} s")


def _manifest(path: Path) -> dict:
    try:
        return json.loads((path / MANIFEST).read_text())
    except (OSError, ValueError):
        return {}


def _mcap_run(path: Path) -> dict[str, str]:
    """The run metadata of an MCAP log (its summary section: no full scan)."""
    from mcap.reader import make_reader

    try:
        with path.open("rb") as f:
            for m in make_reader(f).iter_metadata():
                if m.name == "run":
                    return {k: v.strip('"') for k, v in m.metadata.items() if k != "meta"}
    except Exception:  # noqa: BLE001 - a damaged log is reported, not fatal to the page
        return {"note": "unreadable"}
    return {}


def stage_rows(manifest: dict, cache_root: Path, recorded_dir: Path | None) -> list[dict]:
    """Each data stage's cache key, when it was computed and its MCAP log."""
    rows = []
    if recorded_dir is not None:
        for f in sorted(recorded_dir.glob("*.mcap")):
            run = _mcap_run(f)
            rows.append({"stage": run.get("stage", f.stem), "key": run.get("cache_key", ""),
                         "computed": "when recorded (the file does not say)",
                         "mcap": _rel(f), "note": f"recorded, source {run.get('source', '?')}"})
        return rows
    for stage, key in sorted((manifest.get("upstream") or {}).items()):
        path = cache_root / stage / key
        man = _manifest(path)
        log = path / "run.mcap"
        rows.append({"stage": stage, "key": key, "computed": _utc(man.get("created_unix_s")),
                     "mcap": _rel(log) if log.exists() else "",
                     "note": (f"computed in {man['compute_s']:.1f} s" if "compute_s" in man
                              else "entry not in this cache")
                     + ("" if log.exists() or not man else "; no MCAP log (reads no robot)")})
    return rows


def run_provenance(entry, cfg, results: pd.DataFrame) -> dict:
    """What the page records of a pipeline run: commit, config, host, dates, versions and
    the stages' cache entries (``entry``: the published figures/all entry)."""
    from pipeline.results import provenance as pv

    manifest = entry.manifest
    recorded = cfg.source.kind == "recorded"
    return {
        "commit": git_commit(), "commit note": "the checkout's when the page was written",
        "profile": pv.profile_name(cfg),
        "config_hash": pv.config_hash(cfg),
        "source": f"recorded runs under {cfg.source.dir}" if recorded else "sim (computed)",
        "plant": f"the recorded runs ({cfg.source.dir})" if recorded else "the hardware twin",
        "seeds": _seeds(results), "host": host(),
        "page built": _utc(dt.datetime.now(dt.UTC).timestamp()),
        "tables and figures computed": _utc(manifest.get("created_unix_s")),
        f"{entry.stage} cache key": entry.key, "code fingerprint": manifest.get("code", ""),
        "environment": lock_note(), "versions": manifest.get("versions") or {},
        "stages": stage_rows(manifest, Path(cfg.cache.dir),
                             Path(cfg.source.dir) if recorded else None)}


def lock_note(path: Path = ROOT / "requirements.lock") -> str:
    """The pinned environment the results come from: the lock file and its hash."""
    if not path.exists():
        return "no requirements.lock"
    digest = hashlib.blake2b(path.read_bytes(), digest_size=8).hexdigest()
    return (f"{_rel(path)} (blake2b {digest}): the exact versions make setup installs "
            "(make lock rewrites it)")


def _seeds(results: pd.DataFrame) -> int | str:
    n = pd.to_numeric(results.get("n_seeds"), errors="coerce").max()
    return int(n) if n == n else "-"


def folder_provenance(folder: Path, results: pd.DataFrame, cache_root: Path) -> dict:
    """What a published folder records of its run (the stamps), for rebuilding its page."""
    from pipeline.engine.cache import library_versions

    key = _host_cache_key(folder)
    commit, date = file_commit(folder / "results.csv")
    entry = next((p for p in (cache_root / s / key for s in ("all", "figures")) if key
                  and (p / MANIFEST).exists()), None)
    manifest = _manifest(entry) if entry else {}
    return {
        "commit": commit or git_commit(),
        "commit note": (f"{date}: the commit that last changed {_rel(folder / 'results.csv')}"
                        if commit else "the checkout's (the folder is not committed)"),
        "profile": text_of(results, "profile"), "config_hash": text_of(results, "config_hash"),
        "plant": "the hardware twin", "seeds": _seeds(results), "host": host(),
        "page built": _utc(dt.datetime.now(dt.UTC).timestamp()),
        "tables and figures computed": _utc(manifest.get("created_unix_s"))
        or "not recorded in the folder",
        "cache key": key or "not recorded", "code fingerprint": manifest.get("code", ""),
        "versions": manifest.get("versions") or {**library_versions(),
                                                  "note": "of this environment"},
        "stages": stage_rows(manifest, cache_root, None) if manifest else [],
        "stages note": "" if manifest else (
            "the folder records the tables' cache key only, and that entry is not in this "
            "cache: make figures keeps each stage's log in .cache/<stage>/<key>/run.mcap; "
            "the hardware stages' recorded logs are in data/recorded/")}


def _host_cache_key(folder: Path) -> str:
    """The tables' cache key a run here recorded in ``host.js`` ('' where none)."""
    try:
        text = (folder / HOST_PAGE).read_text(encoding="utf-8")
        return str(json.loads(text.split("=", 1)[1].rstrip().rstrip(";")).get("cache key", ""))
    except (OSError, ValueError, IndexError):
        return ""


def text_of(frame: pd.DataFrame, column: str) -> str:
    return str(frame[column].iloc[0]) if column in frame.columns and len(frame) else "-"


# what only this host's run knows (its commit, machine, clock and measured compute): in
# host.js beside the page, untracked, which the page's script reads (report_assets.HOST_JS)
HOST_PAGE = "host.js"
HOST_FACTS = ("commit", "commit note", "host", "page built", "tables and figures computed")
HOST_STAGE_FACTS = ("computed", "note")
HOST_PLACEHOLDER = "this host's: figures/host.js (make figures writes it)"
HOST_CLAIM_COLUMNS = ("claim", "verdict", "effect", "margin_low", "margin_high", "n_seeds",
                      "counted", "detail")


def split_host(provenance: dict, folder: Path) -> tuple[dict, dict]:
    """``(tracked, host)``: the page's provenance with this host's facts replaced by a
    placeholder, and those facts with the host's measured-compute claims (``host.csv``)."""
    from pipeline.results.tables import HOST_CLAIMS

    tracked = {k: (HOST_PLACEHOLDER if k in HOST_FACTS else v) for k, v in provenance.items()}
    tracked["stages"] = [{k: ("-" if k in HOST_STAGE_FACTS else v) for k, v in s.items()}
                         for s in provenance.get("stages") or []]
    host = {"facts": {k: str(provenance[k]) for k in HOST_FACTS if k in provenance},
            "stages": {str(s.get("stage")): {k: str(s.get(k, "")) for k in HOST_STAGE_FACTS}
                       for s in provenance.get("stages") or []},
            "cache key": next((str(v) for k, v in provenance.items() if
                               k.endswith("cache key") and v != "not recorded"), ""),
            "claims": []}
    if (folder / HOST_CLAIMS).exists():
        table = pd.read_csv(folder / HOST_CLAIMS, keep_default_na=False, na_values=[""])
        cols = [c for c in HOST_CLAIM_COLUMNS if c in table]
        host["claims"] = json.loads(table[cols].to_json(orient="records"))
    return tracked, host


def write_page(folder: Path, provenance: dict, robustness_dir: Path,
               out: Path | None = None) -> Path:
    """Build the page from ``folder``'s tables and figures into ``out`` (or beside them),
    and this host's facts into ``host.js`` beside it (:func:`split_host`)."""
    results, claims = _tables(folder)
    out = out or folder / PAGE
    provenance, host = split_host(provenance, folder)
    (out.parent / HOST_PAGE).write_text("window.HOST_RUN = " + json.dumps(host, indent=1)
                                        + ";\n", encoding="utf-8")
    figures = {f: data_uri(folder / f"{f}.png") for f in FIGURE_FILES
               if (folder / f"{f}.png").exists()}
    robustness, reading, rprov = robustness_inputs(robustness_dir)
    fig = robustness_dir / "fig_robustness.png"
    page = build_page(results, claims, figures=figures, deviations=deviations(),
                      robustness=robustness, robustness_md=reading, provenance=provenance,
                      robustness_provenance=rprov,
                      robustness_image=data_uri(fig) if robustness is not None
                      and fig.exists() else None,
                      outliers=seed_outliers.html_section(folder))
    out = out or folder / PAGE
    out.write_text(page, encoding="utf-8")
    return out


def publish_report(entry, cfg) -> Path:
    """Write ``index.html`` into the run's output directory, from the files just
    published there from ``entry`` (a figures or all cache entry)."""
    from pipeline.results.provenance import output_dir

    out = output_dir(cfg)
    results, _ = _tables(out)
    return write_page(out, run_provenance(entry, cfg, results), Path(cfg.figures.out_dir))


def publish_with_report(entry, cfg) -> list[Path]:
    """Publish a figures or all entry's files, stamped (:mod:`pipeline.results.provenance`),
    then the page built from them."""
    from pipeline.results.provenance import publish

    return [*publish(entry, cfg), publish_report(entry, cfg)]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    folder = Path(args[0]) if args else ROOT / "figures"
    results, _ = _tables(folder)
    path = write_page(folder, folder_provenance(folder, results, ROOT / ".cache"), folder)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
