"""Readings item 22 in the pipeline: ``stage=consistent consistent.reading=emulated``.

Wave w's design comes from :func:`pipeline.results.consistent_emulated.match` over the
runs that seed it (item 21's committed points, ``consistent.points_out``, as its
collecting run wrote them) and this reading's runs of the waves before w. A design point
``consistent.wave=w consistent.index=i`` is an ordinary cached run of the consistent
stage keyed by its values; its per-seed RMS comes from the cache, else from the
committed store ``consistent.emulated_points_out`` under the same key, else is computed
(as item 21's points, :mod:`pipeline.results.consistent_match`). The members are
``e01``, ``e02``, ... (``conf/member/<id>.yaml``, ``+member=<id>``).
"""

from __future__ import annotations

import functools
import hashlib
import json
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml
from omegaconf import DictConfig, OmegaConf, open_dict
from threadpoolctl import threadpool_limits

from madqn import history_match as hm
from pipeline.engine.cache import ROOT, source_fingerprint
from pipeline.results import consistent_emulated as ce
from pipeline.results import consistent_match as cm

READINGS = ("item21", "emulated")
REPORT = "consistent_emulated"  # the report's file stem in figures.out_dir
MEMBER_PREFIX = "e"
DEFAULT_PER_SEED = ROOT / "data" / "results" / "per_seed.csv"  # the default twin's run


def emulated(cfg: DictConfig) -> bool:
    """Whether ``cfg`` runs item 22 (``consistent.reading``; item 21's otherwise)."""
    reading = str(cfg.consistent.get("reading", "item21"))
    if reading not in READINGS:
        raise ValueError(f"consistent.reading={reading!r}; valid: {', '.join(READINGS)}")
    return reading == "emulated"


def _path(p: str) -> Path:
    path = Path(p)
    return path if path.is_absolute() else ROOT / path


def setup(cfg: DictConfig) -> ce.Setup:
    """The match's inputs and observations from ``cfg`` (conf/consistent, observations)."""
    return ce.setup(cm.inputs(cfg), cm.observations(cfg)["entries"])


def stored(cfg: DictConfig) -> dict[str, dict]:
    """This reading's committed design points (``emulated_points_out``) by cache key."""
    path = _path(cfg.consistent.emulated_points_out)
    if not path.exists():
        return {}
    return {r["key"]: r for r in (json.loads(line) for line in path.read_text().splitlines()
                                  if line.strip())}


def _as_runs(s: ce.Setup, rows: list[dict], source: list[int]):
    """Rows of the points' format as the match's arrays: unit (p, d), rms [(p, n)], (p,)."""
    d = len(s.inputs)
    if not rows:
        return np.zeros((0, d)), [np.zeros((0, 0)) for _ in s.ids], np.zeros(0, int)
    x = np.column_stack([inp.unscale(np.array([r["values"][inp.name] for r in rows]))
                         for inp in s.inputs])
    return (x, [np.array([r["rms_mm"][o] for r in rows], float) for o in s.ids],
            np.array(source, int))


def _key_cfg(cfg: DictConfig) -> DictConfig:
    """The configuration without a point or member (what the design depends on)."""
    return cm.point_cfg(cfg, None, None)


def design(cfg: DictConfig, wave: int) -> list[dict[str, float]] | None:
    """Wave ``wave``'s design points' values (by input name), None once the match stopped
    before it; the runs of the waves before it are read (computed when missing)."""
    seed = _path(cfg.consistent.points_out)
    # memoised by the config and the seed store's text (a point's own runs are fixed by
    # their keys, the seed's are not)
    text = seed.read_text() if seed.exists() else ""
    return _design(OmegaConf.to_yaml(_key_cfg(cfg)), hashlib.sha256(text.encode()).hexdigest(),
                   wave)


@functools.lru_cache(maxsize=32)
def _design(cfg_yaml: str, seed_digest: str, wave: int) -> list[dict[str, float]] | None:
    cfg = OmegaConf.create(cfg_yaml)
    c = cfg.consistent
    if not 1 <= wave <= int(c.max_waves):
        return None
    s = setup(cfg)
    seed = seed_rows(cfg)
    own = [r for w in range(1, wave) for r in (wave_rows(cfg, w) or [])]
    x, rms, source = _as_runs(s, seed + own, [0] * len(seed) + [r["wave"] for r in own])
    if not len(x):
        raise ValueError(f"item 22 is seeded by item 21's points: none in "
                         f"{c.points_out} (run make consistent first)")
    with threadpool_limits(1):  # the same reductions on every host
        waves = ce.match(s, x, rms, source, until=wave, n_design=int(c.points_per_wave),
                         max_waves=int(c.max_waves),
                         shrink_stop=shrink_stop(c))
    if len(waves) < wave:
        return None
    w = waves[-1]
    values = hm.to_values(s.inputs, w.unit[w.design])
    return [{inp.name: float(v[j]) for j, inp in enumerate(s.inputs)} for v in values]


def seed_rows(cfg: DictConfig) -> list[dict]:
    """Item 21's committed points (``consistent.points_out``), the runs that seed wave 1."""
    path = _path(cfg.consistent.points_out)
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def point_values(cfg: DictConfig, wave: int, index: int) -> dict[str, float]:
    """The values of design point ``index`` of ``wave`` (from the waves before it)."""
    points = design(cfg, wave)
    if points is None or not 0 <= index < len(points):
        raise ValueError(f"no design point {index} of wave {wave} of readings item 22 "
                         f"({'the match stopped before it' if points is None else len(points)})")
    return points[index]


def _point(cfg: DictConfig, wave: int, index: int, code: str):
    """The point's cache key and its resolver (``code``: the source fingerprint)."""
    from pipeline.engine.runner import Resolver

    resolver = Resolver(cm.point_cfg(cfg, wave, index), code=code)
    return resolver.key("consistent"), resolver


def wave_rows(cfg: DictConfig, wave: int) -> list[dict] | None:
    """Every point of ``wave`` as a store row (wave, index, key, values, rms_mm): from the
    cache, else the committed store, else computed; None once the match stopped."""
    points = design(cfg, wave)
    if points is None:
        return None
    store, out, code = stored(cfg), [], source_fingerprint()
    for i, values in enumerate(points):
        key, resolver = _point(cfg, wave, i, code)
        if resolver.cache.lookup("consistent", key) is None and key in store:
            rms = store[key]["rms_mm"]
        else:
            rms = resolver.ensure("consistent").manifest["meta"]["rms_mm"]
        out.append({"wave": wave, "index": i, "key": key, "values": values, "rms_mm": rms})
    return out


def wave_points(cfg: DictConfig, wave: int) -> list[int] | None:
    """The point indices of ``wave`` to run (None once the match stopped before it): not
    cached and not committed under the same key."""
    points = design(cfg, wave)
    if points is None:
        return None
    store, out, code = stored(cfg), [], source_fingerprint()
    for i in range(len(points)):
        key, resolver = _point(cfg, wave, i, code)
        if key not in store and resolver.cache.lookup("consistent", key) is None:
            out.append(i)
    return out


def history(cfg: DictConfig) -> list[dict]:
    """Every design point of this reading, wave after wave, until the match stops."""
    rows, wave = [], 1
    while (got := wave_rows(cfg, wave)) is not None:
        rows += got
        wave += 1
    return rows


def members(cfg: DictConfig) -> list[dict[str, Any]]:
    """The members (item 22's rule, ``consistent.members`` of them): ``{id, wave, index,
    unit, values}`` each, ids e01, e02, ..."""
    s, seed, own = setup(cfg), seed_rows(cfg), history(cfg)
    if not own:
        return []
    x, rms, source = _as_runs(s, seed + own, [0] * len(seed) + [r["wave"] for r in own])
    c = cfg.consistent
    with threadpool_limits(1):
        waves = ce.match(s, x, rms, source, n_design=int(c.points_per_wave),
                         max_waves=int(c.max_waves), shrink_stop=shrink_stop(c))
        chosen = ce.members(s, x, rms, source, waves, int(c.members))
    out = []
    for k, j in enumerate(chosen, start=1):
        r = own[j - len(seed)]
        out.append({"id": cm.member_id(cfg, MEMBER_PREFIX, k), "wave": r["wave"],
                    "index": r["index"], "unit": x[j], "values": r["values"]})
    return out


def member_yaml(cfg: DictConfig, member: dict[str, Any]) -> str:
    """The member's override file (``+member=<id>`` sets every input), as item 21's."""
    return cm.member_yaml(cfg, member, of="the consistent twins by emulators,",
                          make="make consistent-emulated; docs/readings.md item 22")


def member_cfg(cfg: DictConfig, member: dict[str, Any]) -> DictConfig:
    """``cfg`` as ``+member=<id>`` composes it (the file's tree merged last)."""
    tree = OmegaConf.create(yaml.safe_load(member_yaml(cfg, member)))
    out = _key_cfg(cfg)
    with open_dict(out):
        return OmegaConf.merge(out, tree)


def shrink_stop(c: DictConfig) -> float:
    """The stop rule's shrink threshold: ``consistent.emulated_shrink_stop``, or item 22's."""
    from pipeline.results.implausibility import SHRINK_STOP

    return SHRINK_STOP if c.emulated_shrink_stop is None else float(c.emulated_shrink_stop)


def members_command(cfg: DictConfig) -> list[str]:
    """Write the members' override files to ``consistent.member_conf`` (this reading's
    stale ones removed); the ids of those not committed with their stage keys now."""
    folder = Path(cfg.consistent.member_conf)
    folder.mkdir(parents=True, exist_ok=True)
    chosen = members(cfg)
    for old in folder.glob(f"{cm.member_id(cfg, MEMBER_PREFIX, 0)[:-2]}[0-9]*.yaml"):
        old.unlink()
    for m in chosen:
        (folder / f"{m['id']}.yaml").write_text(member_yaml(cfg, m))
    committed = cm.committed_members(Path(cfg.consistent.emulated_members_out))
    return [m["id"] for m in chosen if committed.get(m["id"], ("",))[0]
            != cm.keys_digest(cm.member_keys(member_cfg(cfg, m)))]


def collect_key(cfg: DictConfig, cached_member) -> dict:
    """The collecting run's key: every point's key, every member's stage keys, the code;
    with ``members_pending``, which members it can read (``cached_member(cfg)``: whether
    a member's claim stages are all cached)."""
    code = source_fingerprint(tuple(f"pipeline/results/{m}.py" for m in (
        "consistent_emulated", "consistent_emulated_report", "consistent_emulated_run",
        "emulator", "implausibility", "sobol", "consistent", "consistent_match", "paper",
        "claims", "claim_checks", "verdict", "rederive", "tables", "seed_outliers")))
    cfgs = {m["id"]: member_cfg(cfg, m) for m in members(cfg)}
    keys = {i: cm.member_keys(c) for i, c in cfgs.items()}
    out = {"reading": "emulated", "seed": [r["key"] for r in seed_rows(cfg)],
           "points": [r["key"] for r in history(cfg)], "code": code, "members": keys,
           "default_per_seed": hashlib.sha256(DEFAULT_PER_SEED.read_bytes()).hexdigest()}
    if bool(cfg.consistent.members_pending):
        committed = cm.committed_members(Path(cfg.consistent.emulated_members_out))
        out["available"] = sorted(i for i, c in cfgs.items() if cached_member(c) or
                                  committed.get(i, ("",))[0] == cm.keys_digest(keys[i]))
    return out


def collect(cfg: DictConfig, workdir: Path, ensure_member, cached_member) -> dict:
    """Write the store, the report (``consistent_emulated.{md,csv}``) and each member's
    per-seed values and override file into ``workdir``; the stage's meta.
    ``ensure_member(cfg)`` computes a member's claim stages (name -> entry); with
    ``members_pending`` a member neither committed nor ``cached_member`` is left out."""
    from pipeline.results import consistent as tables
    from pipeline.results.consistent_emulated_report import write
    from pipeline.results.stage_frames import from_entry

    rows, chosen = history(cfg), members(cfg)
    points = workdir / Path(cfg.consistent.emulated_points_out).name
    points.write_text("".join(json.dumps(r, sort_keys=True) + "\n" for r in rows))
    member_dir = workdir / "members"
    member_dir.mkdir()
    committed = cm.committed_members(Path(cfg.consistent.emulated_members_out))
    done: dict[str, str] = {}
    for m in chosen:
        mcfg = member_cfg(cfg, m)
        digest = cm.keys_digest(cm.member_keys(mcfg))
        (member_dir / f"{m['id']}.yaml").write_text(member_yaml(cfg, m))
        out = member_dir / f"{m['id']}.csv"
        if committed.get(m["id"], ("",))[0] == digest:  # the same stages, computed before
            shutil.copy2(committed[m["id"]][1], out)
        elif bool(cfg.consistent.members_pending) and not cached_member(mcfg):
            continue
        else:
            summaries = {st: from_entry(e) for st, e in ensure_member(mcfg).items()}
            tables.member_per_seed(summaries).to_csv(out, index=False)
        done[m["id"]] = digest
    if chosen:
        tables.member_inputs(cfg, chosen, done).to_csv(member_dir / cm.MEMBERS_FILE,
                                                       index=False)
    claims = member_claims(member_dir) if done else None
    s, seed = setup(cfg), seed_rows(cfg)
    x, rms, source = _as_runs(s, seed + rows, [0] * len(seed) + [r["wave"] for r in rows])
    c = cfg.consistent
    with threadpool_limits(1):
        waves = ce.match(s, x, rms, source, n_design=int(c.points_per_wave),
                         max_waves=int(c.max_waves), shrink_stop=shrink_stop(c))
        write(s, x, rms, source, waves, ce.default_twin(s), workdir / REPORT,
              _path(c.points_out), claims)
    return {"files": [f"{REPORT}.md", f"{REPORT}.csv"], "reading": "emulated",
            "points_file": points.name, "members": [m["id"] for m in chosen],
            "members_done": sorted(done),
            "members_pending": sorted({m["id"] for m in chosen} - set(done))}


def member_claims(member_dir: Path) -> pd.DataFrame:
    """The default twin's statements (its committed per-seed values, ``DEFAULT_PER_SEED``)
    with the verdict over the members under ``member_dir``, as item 21 defines it."""
    from pipeline.results import consistent, rederive

    rows, claims = rederive.rederive(pd.read_csv(DEFAULT_PER_SEED))
    return consistent.extend(rows, claims, member_dir)[1]


def publish(entry, cfg: DictConfig) -> list[Path]:
    """Copy the report to ``figures.out_dir``, the store to ``emulated_points_out``, the
    members' values to ``emulated_members_out`` and their files to ``member_conf``."""
    from pipeline.results.consistent import publish_match

    c, meta = cfg.consistent, entry.manifest["meta"]
    return publish_match(entry, cfg.figures.out_dir, meta["files"], c.emulated_members_out,
                         c.member_conf, meta["points_file"], c.emulated_points_out)


def main(argv: list[str]) -> str:
    """``wave <w> [overrides]``: wave w's point indices to run, comma-separated ('' when
    all are committed, ``stop`` once the match has stopped); ``members [overrides]``:
    write the members' files and print the ids to run. ``consistent.reading=emulated``
    is implied."""
    from hydra import compose, initialize_config_dir

    from pipeline.engine.config import register

    what, rest = argv[0], argv[1:]
    wave = int(rest.pop(0)) if what == "wave" else None
    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="config", overrides=[*rest, "consistent.reading=emulated"])
    if what == "wave":
        points = wave_points(cfg, wave)
        print(f"consistent-emulated: wave {wave}: " + ("the match has stopped" if points is None
              else f"{len(points)} of its {len(design(cfg, wave))} points to run"),
              file=sys.stderr)
        return "stop" if points is None else ",".join(str(i) for i in points)
    if what == "members":
        run = members_command(cfg)
        print(f"consistent-emulated: {len(run)} members to run", file=sys.stderr)
        return ",".join(run)
    raise ValueError(f"unknown command {what!r}; valid: wave, members")


if __name__ == "__main__":
    try:
        print(main(sys.argv[1:]))
    except Exception as exc:  # a bad override or a missing wave: the message alone
        raise SystemExit(f"error: {exc}") from None
