"""Seeds that fail a path (docs/readings.md item 17): per twin, stage and tracked
condition, the seeds whose RMS exceeds ``FACTOR`` times the median seed's.

A report beside the verdict, no verdict of its own (the statement "a policy trained on
one target tracks every path", readings item 15, judges it). Read from per-seed tables
(the format of ``data/results/per_seed.csv``): the default twin's and each committed
member's (``data/results/members/<id>.csv``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.engine.cache import ROOT

FACTOR = 3.0  # set after member m06's seed 0 had been seen failing the 30 g circle
MEMBERS_DIR = ROOT / "data" / "results" / "members"
COLUMNS = ["twin", "stage", "condition", "seed", "rms_mm", "median_mm", "ratio"]


def outliers(per_seed: pd.DataFrame, twin: str = "default",
             factor: float = FACTOR) -> pd.DataFrame:
    """The seeds of ``per_seed`` (kind ``row``, metric ``rms``, a condition that is not a
    point) whose RMS on a condition exceeds ``factor`` times the median over its seeds
    (:data:`COLUMNS`; RMS and median in mm)."""
    rows = per_seed[(per_seed["kind"] == "row") & (per_seed["metric"] == "rms")
                    & ~per_seed["condition"].astype(str).str.startswith("point/")]
    out = []
    for (stage, condition), group in rows.groupby(["experiment", "condition"], sort=False):
        values = group["value"].to_numpy(dtype=float)
        finite = values[np.isfinite(values)]
        if finite.size < 2:
            continue
        median = float(np.median(finite))
        for seed, value in zip(group["seed"], values, strict=True):
            if value > factor * median:
                out.append({"twin": twin, "stage": stage, "condition": condition,
                            "seed": int(seed), "rms_mm": float(value), "median_mm": median,
                            "ratio": float(value) / median})
    return pd.DataFrame(out, columns=COLUMNS)


def member_tables(members_dir: Path = MEMBERS_DIR) -> dict[str, pd.DataFrame]:
    """Each committed member's per-seed table, by id (in members.csv's order)."""
    index = members_dir / "members.csv"
    if not index.exists():
        return {}
    ids = pd.read_csv(index)["id"].astype(str)
    return {i: pd.read_csv(members_dir / f"{i}.csv") for i in ids
            if (members_dir / f"{i}.csv").exists()}


def over_twins(per_seed: pd.DataFrame, members: dict[str, pd.DataFrame] | None = None,
               factor: float = FACTOR) -> pd.DataFrame:
    """:func:`outliers` of the default twin's table, then of each member's."""
    members = member_tables() if members is None else members
    parts = [outliers(per_seed, "default", factor)]
    parts += [outliers(table, twin, factor) for twin, table in members.items()]
    return pd.concat(parts, ignore_index=True)


def lines(per_seed: pd.DataFrame | None,
          members: dict[str, pd.DataFrame] | None = None) -> list[str]:
    """results.md's section "Seeds that fail a path" (nothing without a per-seed table)."""
    if per_seed is None:
        return []
    table = over_twins(per_seed, members)
    head = ["## Seeds that fail a path", "",
            f"Per twin, stage and tracked condition, the seeds whose RMS exceeds {FACTOR:g}x "
            "the median seed's (docs/readings.md item 17; a rule set after member m06's "
            "seed 0 had been seen failing the 30 g circle; no verdict of its own, the "
            "statement \"a policy trained on one target tracks every path\" judges it). "
            f"{len(table)} seed-paths on {table['twin'].nunique()} twin(s).", ""]
    if table.empty:
        return [*head, "None.", ""]
    body = [f"| {r.twin} | {r.stage} | {r.condition} | {r.seed} | {r.rms_mm:.3g} | "
            f"{r.median_mm:.3g} | {r.ratio:.3g} |" for r in table.itertuples()]
    return [*head, "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS), *body, ""]


def per_seed_of(folder: Path) -> pd.DataFrame | None:
    """The per-seed table beside a run's tables (``folder/per_seed.csv``; the default run's
    is ``data/results/per_seed.csv``), None when there is none."""
    for path in (folder / "per_seed.csv", ROOT / "data" / "results" / "per_seed.csv"):
        if path.exists() and (path.parent == folder or folder.resolve() == ROOT / "figures"):
            return pd.read_csv(path)
    return None


def html_section(folder: Path) -> str:
    """The report page's section of the seeds that fail a path ('' without per-seed
    values)."""
    from html import escape

    lines_ = lines(per_seed_of(folder))
    if not lines_:
        return ""
    table = over_twins(per_seed_of(folder))
    head = escape(lines_[2])
    cells = "".join("<tr>" + "".join(f"<td>{escape(str(v))}</td>" for v in (
        r.twin, r.stage, r.condition, r.seed, f"{r.rms_mm:.3g}", f"{r.median_mm:.3g}",
        f"{r.ratio:.3g}")) + "</tr>" for r in table.itertuples())
    body = (f"<table><thead><tr>{''.join(f'<th>{c}</th>' for c in COLUMNS)}</tr></thead>"
            f"<tbody>{cells}</tbody></table>" if len(table) else "<p>None.</p>")
    return (f'<section id="outliers"><h2>Seeds that fail a path</h2><p>{head}</p>{body}'
            "</section>")
