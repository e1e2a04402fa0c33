"""What the figures, tables and all stages share: inputs, cache key, drawing, publishing.

Not a stage (stages never import stages); the three stage modules use it.

With ``source=sim`` the summaries come from the cache (computing missing stages); with
``source=recorded`` from the MCAP files under ``source.dir``. The output is cached too
and copied, stamped with its profile and config hash, to ``figures/`` for the default
configuration and to ``figures/runs/<profile>-<hash>/`` otherwise
(:mod:`pipeline.results.provenance`).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from pipeline.engine.cache import ROOT, source_fingerprint
from pipeline.engine.context import StageContext
from pipeline.engine.registry import DATA_STAGES
from pipeline.results.stage_frames import Summary, from_entry, recorded

CONFIG = ("source", "seeds", "seed")
PAPER_FILES = ("data/paper/reported.yaml", "data/paper/deviations.yaml",
               "data/paper/claims.yaml")
MEMBERS_DIR = "data/results/members"  # the consistent twins' per-seed values (stage consistent)
EMULATED_DIR = "data/results/members_emulated"  # readings item 22's members
EMULATED_REPORT = "figures/consistent_emulated.md"  # item 22's report (its headline)
DYNAMIC_DIR = "data/results/dynamic"  # the dynamic family's stores (readings item 23)


def upstream(cfg) -> list[str]:
    return list(DATA_STAGES) if cfg.source.kind == "sim" else []


def key_extra(cfg) -> dict:
    """Figure code, the paper's numbers and (recorded) the input files also key the output;
    a one-seed or recorded run also the twin's per-seed values its verdicts borrow."""
    h = hashlib.sha256()
    files = [ROOT / f for f in (*PAPER_FILES, EMULATED_REPORT)] + sorted(
        p for d in (MEMBERS_DIR, EMULATED_DIR, DYNAMIC_DIR) for p in (ROOT / d).rglob("*")
        if p.is_file())
    if cfg.source.kind == "recorded":
        files += sorted(Path(cfg.source.dir).glob("*.mcap"))
    if int(cfg.seeds) == 1 or cfg.source.kind == "recorded":
        files.append(ROOT / "data" / "results" / "per_seed.csv")  # the twin's spread (item 20)
    for f in files:
        if f.exists():
            h.update(f.name.encode() + f.read_bytes())
    code = source_fingerprint(("pipeline/figures", *(f"pipeline/results/{m}.py" for m in (
        "paper", "claims", "claim_checks", "claim_outcome", "claim_training",
        "claim_tracking", "verdict", "seed_metrics", "tables", "stage_frames",
        "publish", "provenance", "rederive", "margins", "one_run", "consistent",
        "seed_outliers"))))
    return {"inputs": h.hexdigest()[:16], "figure_code": code}


def load(ctx: StageContext) -> dict[str, Summary]:
    if ctx.cfg.source.kind == "recorded":
        return recorded(ctx.cfg.source.dir)
    return {name: from_entry(e) for name, e in ctx.upstream.items()}


def tables(ctx: StageContext, summaries: dict[str, Summary]) -> list[Path]:
    """Write results.csv/.md/.tex into the stage's workdir."""
    from pipeline.results import claims as claims_mod
    from pipeline.results import consistent, paper, rederive, tables
    from pipeline.results.one_run import judge_one_run

    reported = paper.load_reported(ROOT / PAPER_FILES[0])
    values = paper.per_seed_values(summaries, reported)
    rows = paper.rows_from_per_seed(values)
    found = claims_mod.claim_records(summaries, rows)
    per_seed = rederive.per_seed_table(values, found)
    rows, claims = judge_one_run(rows, claims_mod.claims_frame(found), per_seed)
    # the verdict over the consistent twins beside each row (readings item 21)
    extended, claims_21 = consistent.extend(rows, claims, ROOT / MEMBERS_DIR)
    return list(tables.write_tables(extended, claims_21, ctx.workdir, per_seed,
                                    matches=match_lines(rows, claims)) or [])


def match_lines(rows, claims) -> list[str]:
    """results.md's lines per twin family and reading (readings items 21-23): item 22's
    headline (its report), the verdict over its members and over both readings'
    members, and whether the dynamic family has run."""
    from pipeline.results import consistent
    from pipeline.results.tables import consistent_count_line

    report = ROOT / EMULATED_REPORT
    head = report.read_text().split("\n## Headline\n", 1) if report.exists() else []
    lines = [" ".join(line[2:].split()) for line in
             (head[1].split("\n## ", 1)[0].splitlines() if len(head) == 2 else [])
             if line.startswith("- ") and not line.startswith("- Over ")]
    for dirs, title in (([ROOT / EMULATED_DIR], "item 22's members (quasi-static)"),
                        ([ROOT / MEMBERS_DIR, ROOT / EMULATED_DIR],
                         "both readings' members (quasi-static, the union)")):
        line = consistent_count_line(consistent.extend(rows, claims, dirs)[1], title)
        lines += [line] if line else []
    if not any((ROOT / DYNAMIC_DIR).rglob("*.jsonl")):
        lines.append("The dynamic family (plant=mujoco consistent=dynamic, readings item 23): "
                     "no design point run (`make consistent FAMILY=dynamic`).")
    return lines


def draw_all(ctx: StageContext) -> dict:
    """Every figure and the tables; the meta lists the files."""
    from pipeline.figures import make_all

    summaries = load(ctx)
    # the stage runs alone at the pipeline's end: its figures take the stage processes
    made = make_all(summaries, ctx.workdir, jobs=int(ctx.cfg.jobs),
                    meanwhile=lambda: tables(ctx, summaries))
    return {"files": sorted(Path(p).name for p in made)}


def publish(entry, cfg) -> list[Path]:
    """Copy the cached outputs, stamped, to ``pipeline.results.provenance.output_dir(cfg)``."""
    from pipeline.results import provenance

    return provenance.publish(entry, cfg)
