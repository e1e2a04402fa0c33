"""Median cost of one warm plant step (after compile) for cc, twin variants and nitinol.

Run: ``NUMBA_NUM_THREADS=1 python benchmarks/plant_step.py`` (one core, no threading).
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from madqn.plant import make_plant  # noqa: E402

CASES = {
    "cc": ("cc", {}),
    "twin free": ("twin", {}),
    "twin 30 g": ("twin", {"payload_g": 30.0}),
    "twin foam": ("twin", {"scene": "foam"}),
    "twin rod": ("twin", {"scene": "rod", "rod_contacts_s": ((0.0, 1e9),)}),  # held rod
    "twin rod force": ("twin", {"scene": "rod", "rod_mode": "force",
                                "rod_contacts_s": ((0.0, 1e9),)}),
    "nitinol": ("nitinol", {}),
}


def median_step_us(name: str, params: dict, n_steps: int = 2000) -> float:
    """Median wall time in microseconds of ``Plant.step`` on a slow circle in cable space."""
    plant = make_plant(name, **params)
    plant.reset(seed=0)
    scale = plant.q_limit_mm * 0.6
    ks = np.arange(n_steps + 200)
    q_path = scale * np.stack([np.cos(ks / 80.0), np.sin(ks / 80.0)], axis=1)
    for k in range(200):  # warm up: compile, reach the circle
        plant.step(np.clip(q_path[k] - plant.q_mm, -0.2, 0.2))
    times = np.empty(n_steps)
    for i, k in enumerate(range(200, 200 + n_steps)):
        dq = np.clip(q_path[k] - plant.q_mm, -0.2, 0.2)
        t0 = time.perf_counter()
        plant.step(dq)
        times[i] = time.perf_counter() - t0
    return float(np.median(times) * 1e6)


def main() -> None:
    torch.set_num_threads(1)
    results = {label: median_step_us(name, params) for label, (name, params) in CASES.items()}
    print(f"{'plant':<15} {'median step (us)':>17} {'x cc':>8}")
    for label, us in results.items():
        print(f"{label:<15} {us:17.1f} {us / results['cc']:8.1f}")


if __name__ == "__main__":
    main()
