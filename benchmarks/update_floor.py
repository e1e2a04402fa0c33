"""The learner updates' arithmetic floor of a pipeline run, against a time budget.

A lower bound on the FLOP a run's learner updates must do, from the cached stages'
``episodes.parquet`` (``make figures`` leaves one entry per stage in ``.cache``):

- every stage learns online (``learn=True`` throughout ``madqn.run``), so each control
  step of a learning controller's seed is one update of each of its learners once the
  seed's buffer holds ``learning_starts`` transitions; ``learning_starts`` is subtracted
  from every (condition, controller, seed, ...) group, as if each began with an empty
  buffer (tracking stages inherit full ones, so the true count is a little higher);
- the FLOP of one update is ``madqn.agents.qnet.flop_per_update`` at the net sizes of the
  controller the stage built, rebuilt from the manifest's agent config.

The floor is that FLOP over ``cores`` x a one-core rate measured in the same run:
``sgemm_gflops`` (a 1024^3 fp32 matmul, one thread, sustained for a second) and, where
gcc is present, ``fma_peak_gflops`` (``benchmarks/fma_peak.c``: independent FMAs at the
host's widest vector, 16-wide with AVX-512, reported as ``fma_width``; nothing loaded; no
matmul on this core can run faster). The updates alone cannot take
less than ``floor_s``, whatever else a stage does.
Usage: python benchmarks/update_floor.py [--cache .cache] [--budget-s 300] [--cores N] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pandas as pd
from omegaconf import OmegaConf
from train_speed import sgemm_gflops  # this directory: the script's own path

from madqn.agents.dqn import StackedDQN
from madqn.agents.qnet import flop_per_update
from pipeline.stages.common import make_controller

HERE = Path(__file__).resolve().parent
# columns that tell a run's groups apart; a group's buffer may start empty
GROUP_COLUMNS = ["stage", "condition", "controller", "seed", "shield", "line", "target",
                 "payload_g", "trajectory", "K_mm", "beta"]


def stage_entries(cache: Path) -> dict[str, Path]:
    """``{stage: entry dir}``: each stage's newest cache entry holding episodes (the
    printed table names the entries, so a later smoke run in the same cache shows)."""
    newest: dict[str, Path] = {}
    for ep in cache.glob("*/*/episodes.parquet"):
        stage, entry = ep.parent.parent.name, ep.parent
        if stage not in newest or entry.stat().st_mtime > newest[stage].stat().st_mtime:
            newest[stage] = entry
    return newest


def learner_shape(config: dict, kind: str) -> tuple[int, int, int] | None:
    """(learners per seed, FLOP per learner-update, learning_starts) of the controller
    ``kind`` a stage of manifest ``config`` built, or None if it does not learn."""
    blocks = [v for v in config.values() if isinstance(v, dict) and v.get("kind") == kind]
    if not blocks:
        return None  # not a configured agent (kmoc_open: the open-loop KMOC)
    ctrl = make_controller(OmegaConf.create(blocks[0]), 1, [0])
    core = getattr(ctrl, "core", None)
    if not isinstance(core, StackedDQN):
        return None
    return (core.n, flop_per_update(core.net.sizes, core.cfg.batch_size),
            core.cfg.learning_starts)


def count(entries: dict[str, Path]) -> pd.DataFrame:
    """One row per stage and controller: control steps, learner-updates (lower bound),
    TFLOP of those updates."""
    rows = []
    for stage, entry in sorted(entries.items()):
        ep = pd.read_parquet(entry / "episodes.parquet")
        if ep.empty:
            continue  # a stage with no control loop (jacobian)
        keys = [c for c in GROUP_COLUMNS if c in ep.columns]
        config = json.loads((entry / "manifest.json").read_text())["config"]
        for kind, part in ep.groupby("controller"):
            shape = learner_shape(config, str(kind))
            steps = int(part["steps"].sum())
            updates = flop = 0
            if shape is not None:
                learners, flop_each, starts = shape
                per_group = part.groupby(keys, dropna=False)["steps"].sum()
                updates = int((per_group - starts).clip(lower=0).sum()) * learners
                flop = updates * flop_each
            rows.append({"stage": stage, "entry": entry.name, "controller": kind, "steps": steps,
                         "learner_updates": updates, "tflop": flop / 1e12})
    return pd.DataFrame(rows)


def fma_peak(seconds: float = 1.0) -> tuple[float, int] | None:
    """One core's FMA peak from ``fma_peak.c`` at the host's widest vector (``-march=native``:
    16-wide with AVX-512, else 8-wide): ``(GFLOP/s, floats per vector)``, or None without
    gcc."""
    gcc = shutil.which("gcc")
    if gcc is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        exe = os.path.join(tmp, "fma_peak")
        subprocess.run([gcc, "-O2", "-march=native", str(HERE / "fma_peak.c"), "-o", exe],
                       check=True)
        out = subprocess.run([exe, str(seconds)], check=True, capture_output=True, text=True)
    gflops, _, width = out.stdout.split()
    return float(gflops), int(width)


def fma_peak_gflops(seconds: float = 1.0) -> float | None:
    """:func:`fma_peak`'s GFLOP/s alone, or None without gcc."""
    peak = fma_peak(seconds)
    return None if peak is None else peak[0]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cache", type=Path, default=Path(".cache"))
    p.add_argument("--budget-s", type=float, default=300.0, help="time budget, s")
    p.add_argument("--cores", type=int, default=os.cpu_count() or 1)
    p.add_argument("--json", action="store_true", help="print one JSON line")
    args = p.parse_args()
    entries = stage_entries(args.cache)
    if not entries:
        raise SystemExit(f"no stage results under {args.cache}: run `make figures` first")
    table = count(entries)
    tflop = float(table["tflop"].sum())
    peak = fma_peak()
    rates = {"sgemm_gflops": sgemm_gflops(), "fma_peak_gflops": peak and peak[0]}
    floors = {k: tflop * 1e3 / (args.cores * v) for k, v in rates.items() if v is not None}
    result = {"tflop": tflop, "learner_updates": int(table["learner_updates"].sum()),
              "steps": int(table["steps"].sum()), "cores": args.cores,
              "budget_s": args.budget_s, "fma_width": peak and peak[1], **rates,
              **{k.replace("_gflops", "_floor_s"): v for k, v in floors.items()}}
    if args.json:
        print(json.dumps(result))
        return
    print(table.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
    print(f"\n{result['learner_updates']:,} learner-updates (lower bound), {tflop:.2f} TFLOP")
    for k, floor in floors.items():
        print(f"{k} {rates[k]:.1f}: the updates alone need >= {floor:.0f} s of {args.cores} "
              f"core(s), {floor / args.budget_s:.2f} of the {args.budget_s:.0f} s budget")


if __name__ == "__main__":
    main()
