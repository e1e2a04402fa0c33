"""Median cost of one warm plant step (after compile) for cc, twin variants and nitinol,
and the MuJoCo control period beside the twin's step at the defaults and the prior's corners.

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


def median_step_us(name: str, params: dict, n_steps: int = 2000) -> tuple[float, float]:
    """Median wall and process-CPU time in microseconds of ``Plant.step`` on a slow circle
    in cable space (the CPU time is the honest measure on a shared machine)."""
    plant = make_plant(name, **params)
    plant.reset(seed=0)
    scale = plant.q_limit_mm * 0.6
    ks = np.arange(n_steps + 200)
    q_path = scale * np.stack([np.cos(ks / 80.0), np.sin(ks / 80.0)], axis=1)
    for k in range(200):  # warm up: compile, reach the circle
        plant.step(np.clip(q_path[k] - plant.q_mm, -0.2, 0.2))
    wall, cpu = np.empty(n_steps), np.empty(n_steps)
    for i, k in enumerate(range(200, 200 + n_steps)):
        dq = np.clip(q_path[k] - plant.q_mm, -0.2, 0.2)
        t0, c0 = time.perf_counter(), time.process_time()
        plant.step(dq)
        cpu[i], wall[i] = time.process_time() - c0, time.perf_counter() - t0
    return float(np.median(wall) * 1e6), float(np.median(cpu) * 1e6)


# the dynamic twin beside the twin: the defaults and the prior's corners (conf/consistent:
# disk_g 0.035-0.5 g, k_cable 0.3-60 N/mm), without and with 30 g (hung, and rigid)
LIGHT_STIFF = {"disk_g": 0.035, "k_cable_N_per_mm": 60.0}
HEAVY_SOFT = {"disk_g": 0.5, "k_cable_N_per_mm": 0.3}
DYNAMIC_CASES = {
    "defaults, 0 g": {},
    "defaults, 30 g hung": {"payload_g": 30.0},
    "defaults, 30 g rigid": {"payload_g": 30.0, "payload_rigid": True},
    "light+stiff, 0 g": LIGHT_STIFF,
    "light+stiff, 30 g hung": {**LIGHT_STIFF, "payload_g": 30.0},
    "heavy+soft, 0 g": HEAVY_SOFT,
    "heavy+soft, 30 g hung": {**HEAVY_SOFT, "payload_g": 30.0},
}
DYNAMIC_ONLY = ("payload_rigid",)  # names the twin does not take


def main() -> None:
    torch.set_num_threads(1)
    results = {label: median_step_us(name, params)[0]
               for label, (name, params) in CASES.items()}
    print(f"{'plant':<15} {'median step (us)':>17} {'x cc':>8}")
    for label, us in results.items():
        print(f"{label:<15} {us:17.1f} {us / results['cc']:8.1f}")
    print(f"\n{'case':<24} {'twin step':>10} {'mujoco period':>14} {'us/substep':>11} "
          f"{'x twin':>7}   (us; wall, then CPU)")
    for label, params in DYNAMIC_CASES.items():
        twin = median_step_us("twin", {k: v for k, v in params.items() if k not in DYNAMIC_ONLY})
        dyn = median_step_us("mujoco", params, n_steps=400)
        n_sub = make_plant("mujoco", **params).n_substeps
        for clock, tw, dy in (("wall", twin[0], dyn[0]), ("cpu", twin[1], dyn[1])):
            print(f"{label + ' ' + clock:<24} {tw:10.1f} {dy:14.1f} {dy / n_sub:11.1f} "
                  f"{dy / tw:7.1f}")


if __name__ == "__main__":
    main()
