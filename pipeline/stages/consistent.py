"""Beyond the paper: the twins the paper's own baseline recognises (readings item 21).

``consistent.wave=<w> consistent.index=<i>`` runs one design point (KMOC alone, the
point's values, every seed); ``+member=<id>`` (conf/member/<id>.yaml) with this stage
computes the member's claim stages; neither collects: every point (computing missing
ones), every member's claims, and writes ``consistent.csv``, ``fig_consistent.{png,pdf}``,
``consistent.md`` and per member ``members/<id>.csv``, copied out by :func:`publish`.
`make consistent` runs the waves and members as Hydra multiruns. See
pipeline/results/consistent_match.py and pipeline/results/consistent.py.
``consistent.reading=emulated`` runs readings item 22 the same way (its design points,
its collecting run's ``consistent_emulated.*``; `make consistent-emulated`, see
pipeline/results/consistent_emulated_run.py).
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from pipeline.engine.context import StageContext
from pipeline.engine.plants import make_plants
from pipeline.results import consistent_emulated_run as cer
from pipeline.results import consistent_match as cm
from pipeline.stages.common import make_controller, path_of, shield_on

CONFIG = ("seeds", "seed", "stack_slots", "consistent", "robot", "plant", "effects",
          "scene.gravity", "baseline_kmoc", "shield", "payload", "trajectory", "nitinol")
# a member and the collecting run resolve the claim stages from the whole config: their
# keys (key_extra) key every value they read
STRICT = False


def _role(cfg) -> str:
    c = cfg.consistent
    if c.wave is not None or c.index is not None:
        if c.wave is None or c.index is None:
            raise ValueError("a design point needs both consistent.wave and consistent.index")
        return "point"
    return "member" if c.member else "collect"


def upstream(cfg) -> list[str]:
    return []


def member_keys(cfg) -> dict[str, str]:
    """The keys of a member's claim stages (nothing is computed)."""
    from pipeline.engine.runner import Resolver
    from pipeline.results.robustness_map import CLAIM_STAGES

    resolver = Resolver(cfg)
    return {s: resolver.key(s) for s in CLAIM_STAGES}


def key_extra(cfg) -> dict:
    """A point: its values; a member: its claim stages' keys; the collecting run: every
    wave's points, every member's stage keys and the code that tabulates them."""
    from pipeline.engine.cache import source_fingerprint
    from pipeline.results import consistent as tables

    role = _role(cfg)
    if role == "point":
        wave, index = int(cfg.consistent.wave), int(cfg.consistent.index)
        return {"values": (cer.point_values if cer.emulated(cfg) else cm.point_values)(
            cfg, wave, index)}
    if role == "member":
        return {"stages": member_keys(cfg)}
    if cer.emulated(cfg):
        return cer.collect_key(cfg, _cached)
    waves = cm.history(cfg)
    code = source_fingerprint(("madqn/history_match.py", "pipeline/figures/fig_consistent.py", *(
                                   f"pipeline/results/{m}.py" for m in (
                                       "consistent", "consistent_match", "paper", "claims",
                                       "claim_checks", "verdict", "rederive"))))
    cfgs = {m["id"]: cm.member_cfg(cfg, m) for m in cm.members(cfg)}
    keys = {i: member_keys(c) for i, c in cfgs.items()}
    out = {"points": [w.unit.round(12).tolist() for w in waves],
           "observations": cm.observations(cfg)["entries"], "members": keys, "code": code}
    if bool(cfg.consistent.members_pending):  # which members a pending collect can read
        committed = tables.committed_members(Path(cfg.consistent.members_out))
        out["available"] = sorted(i for i, c in cfgs.items() if _cached(c) or
                                  committed.get(i, ("",))[0] == cm.keys_digest(keys[i]))
    return out


def _ensure_member(cfg) -> dict:
    from pipeline.engine.runner import Resolver
    from pipeline.results.robustness_map import CLAIM_STAGES

    resolver = Resolver(cfg)
    out = {}
    for stage in CLAIM_STAGES:
        resolver.prefetch(stage, int(cfg.jobs))
        out[stage] = resolver.ensure(stage)
    return out


def evaluate(cfg: DictConfig) -> dict[str, list[float]]:
    """KMOC's RMS (mm) per observation and seed on ``cfg``: the 3-D step (``kind: kmoc``)
    on the twin's circle and square under the payload stage's 30 g and on the tube's under
    the nitinol stage's 10 g, built as those stages build them. No training."""
    from madqn.plant import make_plant
    from madqn.run import Condition, run_stacked, run_trajectory
    from pipeline.results.seed_metrics import track_rms_per_seed

    seeds = [int(cfg.seed) + i for i in range(int(cfg.seeds))]
    n, kmoc = len(seeds), OmegaConf.merge(cfg.baseline_kmoc, {"kind": "kmoc"})
    tube_params = OmegaConf.to_container(cfg.nitinol.robot)
    tube = make_plant("nitinol", **tube_params)
    geometry = {"length_mm": float(tube.length_mm), "r_mm": float(tube.r_mm)}
    runs = [(cfg.trajectory.paths, cfg.trajectory.lead_in_steps, None,
             dict(payload_g=float(cfg.payload.trajectory_payload_g))),
            (cfg.nitinol.paths, cfg.nitinol.lead_in_steps, geometry,
             dict(model="nitinol", params=tube_params, payload_g=float(cfg.nitinol.payload_g)))]
    out = []
    for paths, lead_in, geom, plants in runs:
        conds = [Condition(make_plants(cfg, n, **plants), make_controller(kmoc, n, seeds, geom),
                           path_of(paths[shape]), shield_on(cfg), seeds=seeds)
                 for shape in ("circle", "square")]
        for res in run_stacked(run_trajectory, conds, max_slots=int(cfg.stack_slots),
                               lead_in_steps=int(lead_in)):
            out.append(track_rms_per_seed(res.steps).sort_index().tolist())
    ids = cm.observations(cfg)["ids"]
    return dict(zip(ids, out, strict=True))


def compute(ctx: StageContext) -> dict:
    from pipeline.figures import fig_consistent
    from pipeline.results import consistent as tables
    from pipeline.results.stage_frames import from_entry

    cfg = ctx.cfg
    role = _role(cfg)
    if role == "point":
        wave, index = int(cfg.consistent.wave), int(cfg.consistent.index)
        values = (cer.point_values if cer.emulated(cfg) else cm.point_values)(cfg, wave, index)
        t0 = time.perf_counter()
        rms = evaluate(cm.apply(cfg, values))
        return {"wave": wave, "index": index, "values": values, "rms_mm": rms,
                "wall_s": round(time.perf_counter() - t0, 2), "files": []}
    if role == "member":
        return {"member": cfg.consistent.member, "files": [],
                "entries": {s: e.key for s, e in _ensure_member(cfg).items()}}
    if cer.emulated(cfg):
        return cer.collect(cfg, ctx.workdir, _ensure_member, _cached)
    waves, chosen = cm.history(cfg), cm.members(cfg)
    table = tables.design_table(cfg, waves, chosen)
    table.to_csv(ctx.workdir / "consistent.csv", index=False)
    cm.write_points(cfg, waves, ctx.workdir / Path(cfg.consistent.points_out).name)
    member_dir = ctx.workdir / "members"
    member_dir.mkdir()
    committed = tables.committed_members(Path(cfg.consistent.members_out))
    done: dict[str, str] = {}
    for m in chosen:
        mcfg = cm.member_cfg(cfg, m)
        digest = cm.keys_digest(member_keys(mcfg))
        out = member_dir / f"{m['id']}.csv"
        (member_dir / f"{m['id']}.yaml").write_text(cm.member_yaml(cfg, m))
        if committed.get(m["id"], ("",))[0] == digest:  # the same stages, computed before
            shutil.copy2(committed[m["id"]][1], out)
        elif bool(cfg.consistent.members_pending) and not _cached(mcfg):
            continue
        else:
            summaries = {s: from_entry(e) for s, e in _ensure_member(mcfg).items()}
            tables.member_per_seed(summaries).to_csv(out, index=False)
        done[m["id"]] = digest
    if chosen:
        tables.member_inputs(cfg, chosen, done).to_csv(member_dir / tables.MEMBERS_FILE,
                                                       index=False)
    (ctx.workdir / "consistent.md").write_text(tables.reading(cfg, waves, chosen, done))
    figures = fig_consistent.make(table, cm.inputs(cfg), ctx.workdir)
    return {"files": ["consistent.csv", "consistent.md", *(Path(p).name for p in figures)],
            "members": [m["id"] for m in chosen], "members_done": sorted(done)}


def _cached(cfg) -> bool:
    """Whether every claim stage of ``cfg`` is in the cache (nothing is computed)."""
    from pipeline.engine.runner import Resolver
    from pipeline.results.robustness_map import CLAIM_STAGES

    resolver = Resolver(cfg)
    return all(resolver.cache.lookup(s, resolver.key(s)) is not None for s in CLAIM_STAGES)


def publish(entry, cfg) -> list[Path]:
    """Copy the match's files to ``figures.out_dir``, the members' per-seed values and
    inputs to ``data/results/members/`` and their override files to ``conf/member/``
    (a point or a member run publishes nothing)."""
    meta = entry.manifest["meta"]
    files = meta.get("files", [])
    if not files:
        return []
    if meta.get("reading") == "emulated":
        return cer.publish(entry, cfg)
    from pipeline.results import consistent as tables

    c = cfg.consistent
    return tables.publish_match(entry, cfg.figures.out_dir, files, c.members_out, c.member_conf,
                                Path(c.points_out).name, c.points_out)
