"""README "Extending": a controller in a module of its own and one config file runs a
stage with no other edit; each agent kind's schema refuses another kind's fields."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROP = textwrap.dedent('''
    """A proportional controller in cable space: dq = gain * delta, bounded per step."""
    import numpy as np

    from madqn.agents.base import Controller, seed_list


    class Prop(Controller):
        kind = "prop"
        discrete = False

        def __init__(self, n_seeds: int = 1, seed=0, gain: float = 0.5,
                     dq_max_mm: float = 0.2):
            self.n_seeds, self.seeds = int(n_seeds), seed_list(n_seeds, seed)
            self.gain, self.dq_max_mm = float(gain), float(dq_max_mm)

        def act(self, delta_mm, q_mm, explore=True, active=None, target_mm=None):
            d = np.asarray(delta_mm, dtype=float)
            return np.clip(self.gain * d, -self.dq_max_mm, self.dq_max_mm)

        def init_kwargs(self):
            return {"n_seeds": self.n_seeds, "seed": list(self.seeds), "gain": self.gain,
                    "dq_max_mm": self.dq_max_mm}

        def _rows(self, seeds):
            return {}

        def _set_rows(self, seeds, rows):
            pass
''')

CONF = textwrap.dedent("""
    defaults:
      - prop_schema
      - _self_
    kind: prop
    gain: 0.4
""")


def _pipeline(tmp_path: Path, *overrides: str) -> subprocess.CompletedProcess:
    (tmp_path / "mylab_prop.py").write_text(PROP)
    (tmp_path / "conf" / "agent").mkdir(parents=True, exist_ok=True)
    (tmp_path / "conf" / "agent" / "prop.yaml").write_text(CONF)
    env = {**os.environ, "MADQN_CONTROLLERS": "mylab_prop",
           "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])}
    return subprocess.run([sys.executable, "-m", "pipeline", *overrides,
                           f"hydra.searchpath=[file://{tmp_path}/conf]",
                           f"cache.dir={tmp_path}/cache", f"hydra.run.dir={tmp_path}/out"],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)


@pytest.mark.timeout(600)
def test_a_controller_in_its_own_module_runs_a_smoke_stage(tmp_path):
    out = _pipeline(tmp_path, "stage=trajectory", "agent=prop", "profile=smoke", "jobs=1")
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
    import pandas as pd

    (summary,) = (tmp_path / "cache" / "trajectory").glob("*/summary.parquet")
    steps = pd.read_parquet(summary)
    assert "prop" in set(steps["controller"]), sorted(set(steps["controller"]))


def test_another_kinds_field_is_refused_by_name(tmp_path):
    out = _pipeline(tmp_path, "stage=trajectory", "agent=prop", "profile=smoke",
                    "agent.gamma=0.9")
    assert out.returncode == 2  # one line, before anything runs (pipeline.engine.checked)
    assert out.stderr.startswith("error: agent.gamma: is not a parameter of agent kind 'prop'")
    out = _pipeline(tmp_path, "stage=trajectory", "profile=smoke", "baseline_kmoc.lr=0.1")
    assert out.returncode == 2 and out.stderr.startswith(
        "error: baseline_kmoc.lr: is not a parameter of agent kind 'kmoc'")


def test_a_field_missing_from_the_schema_line_is_still_refused(make_cfg):
    """A yaml without the `<kind>_schema` default is checked against the signature."""
    from omegaconf import OmegaConf

    from madqn.validate import InvalidValue
    from pipeline.engine.validate import validate

    cfg = make_cfg("stage=trajectory", "profile=smoke")
    OmegaConf.set_struct(cfg, False)
    cfg.baseline_kmoc = {"kind": "kmoc", "gamma": 0.9}
    with pytest.raises(InvalidValue, match="baseline_kmoc.gamma.*not a parameter of agent "
                                           "kind 'kmoc'"):
        validate(cfg)
