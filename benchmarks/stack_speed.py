"""A stage's conditions one by one against stacked passes (``madqn.run.run_stacked``).

The trajectory stage's shape of work: ``--conditions`` conditions of a ``--seeds``-seed
MADQN (the paper's network, batch and schedule) tracking a circle on the twin with online
learning, first each condition alone, then stacked ``max_slots`` seed slots a pass for
each ``--slots`` value, in ``--rounds`` interleaved rounds. Reports control steps per
second per variant (best round) and the ratio to one by one, all measured in one run,
and checks every condition's rows are identical.

Usage: python benchmarks/stack_speed.py [--conditions 4] [--seeds 3] [--steps 300]
       [--slots 6 12] [--rounds 3] [--threads 1] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import pandas as pd
import torch

from madqn.agents import MADQN
from madqn.plant import make_plant
from madqn.run import Condition, run_stacked, run_trajectory
from madqn.shield import OFF, ShieldConfig
from madqn.task import circle


def conditions(n_conditions: int, n_seeds: int, path: np.ndarray) -> list[Condition]:
    """Fresh conditions: shield on and off alternating; learning starts after 20 steps
    so the timed steps are learning steps, as in a stage with trained weights."""
    seeds = list(range(n_seeds))
    return [Condition([make_plant("twin") for _ in seeds],
                      MADQN(n_seeds=n_seeds, seed=seeds, learning_starts=20), path,
                      ShieldConfig() if k % 2 == 0 else OFF, seeds=seeds)
            for k in range(n_conditions)]


def timed(n_conditions, n_seeds, path, max_slots):
    conds = conditions(n_conditions, n_seeds, path)
    t0 = time.perf_counter()
    out = run_stacked(run_trajectory, conds, max_slots=max_slots, lead_in_steps=0,
                      progress=False)
    return time.perf_counter() - t0, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--conditions", type=int, default=4)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=300, help="path samples per condition")
    ap.add_argument("--slots", type=int, nargs="+", default=[6, 12],
                    help="max_slots values to time (seed slots a pass)")
    ap.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (best of)")
    ap.add_argument("--json", action="store_true", help="print one JSON object last")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    path = circle(period_s=args.steps / 20.0)
    timed(1, 1, path[:30], None)  # warm up: numba kernels, torch
    steps = args.conditions * args.seeds * len(path)
    variants = [None, *args.slots]
    best = dict.fromkeys(variants, np.inf)
    base = None
    for _ in range(args.rounds):  # interleaved rounds, best of each: the machine is noisy
        for slots in variants:
            wall_s, out = timed(args.conditions, args.seeds, path, slots)
            best[slots] = min(best[slots], wall_s)
            if base is None:
                base = out
            for a, b in zip(base, out, strict=True):  # the same numbers, condition by condition
                pd.testing.assert_frame_equal(a.steps, b.steps)
    report = {"conditions": args.conditions, "seeds": args.seeds, "steps": steps,
              "rounds": args.rounds, "one_by_one_steps_per_s": steps / best[None]}
    print(f"{'variant':<22} {'steps/s':>9} {'ratio':>7}")
    print(f"{'one by one':<22} {steps / best[None]:9.0f} {1.0:7.2f}")
    for slots in args.slots:
        report[f"stacked_{slots}_steps_per_s"] = steps / best[slots]
        report[f"stacked_{slots}_ratio"] = best[None] / best[slots]
        print(f"{f'stacked, {slots} slots':<22} {steps / best[slots]:9.0f} "
              f"{best[None] / best[slots]:7.2f}")
    if args.json:
        print(json.dumps(report))


if __name__ == "__main__":
    main()
