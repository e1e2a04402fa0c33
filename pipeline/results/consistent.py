"""What the history match says (readings item 21): the design table, the reading in
words, each member's per-seed values, and the columns the results tables gain.

``extend(rows, claims, members_dir)`` is the tables' hook: ``claims.csv`` gains
``verdict_consistent`` (holds, contradicted or inconclusive on every member, else
depends), ``consistent_tally`` (how many members give each verdict),
``consistent_split`` and each member's verdict (``verdict_<id>``); ``results.csv`` gains
each reproduced number's range over the members (``consistent_low``,
``consistent_high``), read from the committed ``data/results/members/`` (no columns when
no member has run).
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from madqn import history_match as hm
from pipeline.results import consistent_match as cm

# the members' index is read through this module too (the consistent stage)
from pipeline.results.consistent_match import MEMBERS_FILE, committed_members  # noqa: F401

VERDICTS = ("holds", "contradicted", "inconclusive")
ROW_KEY = ["experiment", "condition", "metric"]
PINNED_BELOW = 0.5  # an input whose consistent points span under half its range is pinned
FREE_ABOVE = 0.9  # one whose points span over 90 % of it stays free


def design_table(cfg: DictConfig, waves: list[hm.Wave], chosen: list[dict]) -> pd.DataFrame:
    """Every design point of every wave: its inputs, KMOC's RMS per observation (mean and
    seeds' sd), I per observation, ``I_max``, ``not_implausible``, ``wave``, ``member``."""
    ins, obs = cm.inputs(cfg), cm.observations(cfg)
    member_of = {(m["wave"], m["index"]): m["id"] for m in chosen}
    out = []
    for w in waves:
        values = hm.to_values(ins, w.unit)
        for i in range(len(w.unit)):
            row: dict[str, Any] = {"wave": w.number, "index": i}
            row.update({inp.name: float(values[i, j]) for j, inp in enumerate(ins)})
            for k, o in enumerate(obs["ids"]):
                row[f"{o}_mm"] = float(w.mean[i, k])
                row[f"{o}_sd_mm"] = float(np.sqrt(w.var[i, k]))
                row[f"I_{o}"] = float(w.i_obs[i, k])
            row["I_max"] = float(np.nanmax(w.i_obs[i]))
            row["not_implausible"] = bool(w.keep[i])
            row["member"] = member_of.get((w.number, i), "")
            out.append(row)
    return pd.DataFrame(out)


def member_inputs(cfg: DictConfig, chosen: list[dict],
                  done: dict[str, str] | None = None) -> pd.DataFrame:
    """One row per member: id, wave, index, ``stage_keys`` (the digest of its claim stages'
    keys, :func:`cm.keys_digest`, where its per-seed values were written; empty while
    pending), each input's value and its unit coordinate."""
    ins, done = cm.inputs(cfg), done or {}
    return pd.DataFrame([{"id": m["id"], "wave": m["wave"], "index": m["index"],
                          "stage_keys": done.get(m["id"], ""), **m["values"],
                          **{f"unit_{inp.name}": float(m["unit"][j])
                             for j, inp in enumerate(ins)}} for m in chosen])


def member_per_seed(summaries) -> pd.DataFrame:
    """A member's per-seed table (the format of data/results/per_seed.csv)."""
    from pipeline.results import claims as claims_mod
    from pipeline.results import paper, rederive

    values = paper.per_seed_values(summaries, paper.load_reported())
    found = claims_mod.claim_records(summaries, paper.rows_from_per_seed(values))
    return rederive.per_seed_table(values, found)


def reading(cfg: DictConfig, waves: list[hm.Wave], chosen: list[dict],
            done: dict[str, str] | None = None) -> str:
    """``consistent.md``: the waves, which inputs are pinned and which free, the fraction
    of the prior volume left, the members (those in ``done`` run, the others pending; all
    run when None); or, with no consistent point, which observation no twin reaches and
    by how much."""
    ins, obs = cm.inputs(cfg), cm.observations(cfg)
    unit = np.concatenate([w.unit for w in waves])
    keep = np.concatenate([w.keep for w in waves])
    lines = ["# The consistent twins: a history match on KMOC's reported RMS", "",
             "docs/readings.md item 21. Observations (data/paper/observations.yaml): "
             + ", ".join(f"{o} {z:g} mm" for o, z in zip(obs["ids"], obs["z"], strict=True))
             + f"; {int(cfg.seeds)} seeds per point; a point is not implausible when its "
             f"largest I is at most {hm.CUT:g}.", ""]
    for w in waves:
        lines.append(f"- wave {w.number}: {len(w.unit)} points in a box of "
                     f"{hm.box_volume(w.box):.3g} of the prior, {int(w.keep.sum())} not "
                     f"implausible")
    lines += ["", f"Stopped: {waves[-1].stop or 'the waves configured ran'}.", ""]
    if not keep.any():
        mean = np.concatenate([w.mean for w in waves])
        i_obs = np.concatenate([w.i_obs for w in waves])
        lines += ["**No design point is consistent with the paper's KMOC numbers.** Per "
                  "observation, the closest any twin came:", ""]
        lines += [f"- {s}" for s in hm.unreached(obs["z"], mean, i_obs, obs["ids"])]
        lines += ["", "No member was chosen; the verdict over the consistent twins is "
                  "undefined. A twin reaching the observations needs a mechanism the "
                  "inputs' ranges do not hold (the observation with the largest smallest I "
                  "names where)."]
        return "\n".join(lines) + "\n"
    first = waves[0]
    lines.append(f"Fraction of the prior volume left: {first.keep.mean():.3g} (wave 1's "
                 f"space-filling points over the whole prior not implausible); the last "
                 f"wave's box holds {hm.box_volume(hm.refocus(unit, keep)):.3g} of it (the kept "
                 "points' range widened by one gap per side, readings item 21).")
    lines += ["", "| input | range | consistent points span | share of range | reads |",
              "|---|---|---|---|---|"]
    kept_values = hm.to_values(ins, unit[keep])
    for j, inp in enumerate(ins):
        share = float(np.ptp(unit[keep, j])) if keep.sum() > 1 else 0.0
        state = ("pinned" if share < PINNED_BELOW else "free" if share > FREE_ABOVE
                 else "narrowed")
        lines.append(f"| {inp.name} | {inp.low:g}-{inp.high:g} {inp.unit} | "
                     f"{kept_values[:, j].min():.4g}-{kept_values[:, j].max():.4g} | "
                     f"{share:.2f} | {state} |")
    lines += ["", f"Members ({len(chosen)}, maximin over the points not implausible): "
              + ", ".join(f"{m['id']} (wave {m['wave']}, point {m['index']})" for m in chosen)
              + "; each `conf/member/<id>.yaml`, its per-seed values "
              "`data/results/members/<id>.csv`."]
    pending = [m["id"] for m in chosen if done is not None and m["id"] not in done]
    if pending:
        lines += ["", f"**Pending:** the verdict of {', '.join(pending)} has not been run; "
                  f"the verdict over the consistent twins reads {len(chosen) - len(pending)} "
                  f"of the {len(chosen)} members (`make consistent` runs the rest)."]
    return "\n".join(lines) + "\n"


def _verdict_over(verdicts: list[str]) -> str:
    found = set(verdicts)
    return f"{found.pop()} on every member" if len(found) == 1 else "depends"


def extend(rows: pd.DataFrame, claims: pd.DataFrame,
           members_dir: Path | list[Path]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``rows`` with ``consistent_low``/``consistent_high`` and ``claims`` with
    ``verdict_consistent``/``consistent_split`` from the members under ``members_dir``
    (several folders: their union; unchanged when no member has run)."""
    from pipeline.results import rederive, seed_outliers

    dirs = [members_dir] if isinstance(members_dir, Path) else list(members_dir)
    found = [pd.read_csv(d / MEMBERS_FILE).assign(folder=str(d)) for d in dirs
             if (d / MEMBERS_FILE).exists()]
    inputs = pd.concat(found, ignore_index=True) if found else pd.DataFrame()
    where = dict(zip(inputs.get("id", []), inputs.get("folder", []), strict=True))
    inputs = inputs.drop(columns="folder", errors="ignore")
    ids = [i for i in inputs.get("id", []) if (Path(where[i]) / f"{i}.csv").exists()]
    if not ids:  # no member has run: the tables as they were
        return rows, claims
    rows, claims = rows.copy(), claims.copy()
    rows["consistent_low"] = rows["consistent_high"] = np.nan
    claims["verdict_consistent"] = claims["consistent_tally"] = claims["consistent_split"] = ""
    claims["consistent_cause"] = ""
    claims["consistent_members"] = f"{len(ids)} of {len(inputs)}"
    per_seed = {i: pd.read_csv(Path(where[i]) / f"{i}.csv") for i in ids}
    derived = {i: rederive.rederive(t) for i, t in per_seed.items()}
    failing = {i: set(seed_outliers.outliers(t)["stage"]) for i, t in per_seed.items()}
    reproduced = pd.concat([r.drop_duplicates(ROW_KEY).set_index(ROW_KEY)["reproduced"].rename(i)
                            for i, (r, _) in derived.items()], axis=1)
    lo, hi = reproduced.min(axis=1), reproduced.max(axis=1)
    keys = pd.MultiIndex.from_frame(rows[ROW_KEY])
    rows["consistent_low"], rows["consistent_high"] = lo.reindex(keys).values, hi.reindex(
        keys).values
    per = {i: c.drop_duplicates("claim").set_index("claim")["verdict"]
           for i, (_, c) in derived.items()}
    inputs = inputs.set_index("id").loc[ids]
    names = [c for c in inputs.columns if c not in ("wave", "index", "stage_keys")
             and not c.startswith("unit_")]
    own = [f"verdict_{i}" for i in ids]  # each member's verdict, as the twin's is ``verdict``
    for i, col in zip(ids, own, strict=True):
        claims[col] = [str(per[i].get(c, "")) for c in claims["claim"]]
    for k in range(len(claims)):
        verdicts = claims.iloc[k][own].tolist()
        if set(verdicts) - set(VERDICTS):  # a claim no member judges over seeds
            continue
        claims.loc[claims.index[k], "verdict_consistent"] = _verdict_over(verdicts)
        claims.loc[claims.index[k], "consistent_tally"] = ", ".join(
            f"{verdicts.count(v)} {v}" for v in ("holds", "inconclusive", "contradicted"))
        if len(set(verdicts)) > 1:
            claims.loc[claims.index[k], "consistent_split"] = split_text(inputs, names,
                                                                        verdicts)
            stages = {p.strip() for p in str(claims.iloc[k].get("stage", "")).split(",")}
            claims.loc[claims.index[k], "consistent_cause"] = split_cause(
                [stages & failing[i] for i in ids], verdicts)
    return rows, claims


def split_cause(failing: list[set[str]], verdicts: list[str]) -> str:
    """What a member split depends on (readings item 22): each member's stages of the
    statement with a seed that fails a path (``failing``) and its verdict. Without the
    members that have such a seed, one verdict left: a seed's policy failure; several:
    the members' physics; none left: undecided."""
    left = {v for f, v in zip(failing, verdicts, strict=True) if not f}
    if not left:
        return "undecided (every member has a seed that fails a path there)"
    return "a seed's policy failure" if len(left) == 1 else "the members' physics"


def split_text(inputs: pd.DataFrame, names: list[str], verdicts: list[str]) -> str:
    """The split rule's stump (readings item 21) and how many inputs, each alone, separate
    the members as well: the stump is evidence of its input only when that number is small
    ('' when the verdicts give no stump)."""
    def stump(cols: list[str]) -> hm.Split | None:
        return hm.split(cols, inputs[cols].to_numpy(float),
                        inputs[[f"unit_{n}" for n in cols]].to_numpy(float), verdicts)

    best = stump(names)
    if best is None:
        return ""
    tied = sum(1 for n in names if (s := stump([n])) is not None and s.correct == best.correct)
    return f"{best}; {tied} of {len(names)} inputs separate as well"


def publish_match(entry, out_dir: str, files: list[str], members_out: str, member_conf: str,
                  points_file: str, points_out: str) -> list[Path]:
    """Copy a collecting run's ``files`` to ``out_dir``, its members' per-seed values to
    ``members_out`` (stale ones removed) and their override files to ``member_conf``, and
    its store ``points_file`` to ``points_out``; the files written, the store last."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    done = []
    for name in files:
        shutil.copy2(entry.path / name, out / name)
        done.append(out / name)
    members, conf = Path(members_out), Path(member_conf)
    members.mkdir(parents=True, exist_ok=True)
    conf.mkdir(parents=True, exist_ok=True)
    for old in members.glob("*.csv"):
        old.unlink()
    for src in (entry.path / "members").glob("*.csv"):
        shutil.copy2(src, members / src.name)
        done.append(members / src.name)
    for src in (entry.path / "members").glob("*.yaml"):
        shutil.copy2(src, conf / src.name)
    points = Path(points_out)
    points.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(entry.path / points_file, points)
    return [*done, points]
