"""plant=mujoco in the pipeline: its config group and checks, MuJoCo's version in the keys
of the stages that run it only, and the dynamics stage on both engines."""

from __future__ import annotations

import json
import subprocess
import sys
from importlib import metadata

import pytest

from madqn.validate import InvalidValue
from pipeline.engine.runner import Resolver
from pipeline.engine.validate import validate
from pipeline.results.stage_frames import from_entry
from tests.conftest import ROOT


def test_plant_mujoco_carries_the_dynamic_parameters_and_the_twin_none(make_cfg):
    cfg = make_cfg("plant=mujoco", "plant.dynamic.string_mm=40")
    assert cfg.plant.kind == "mujoco" and cfg.plant.dynamic.string_mm == 40
    assert cfg.plant.dynamic.integrator == "implicitfast"  # the library's default
    assert make_cfg().plant.dynamic is None


@pytest.mark.parametrize("override, key", [("plant.dynamic.timestep_s=-1", "timestep_s"),
                                           ("plant.dynamic.integrator=leapfrog", "integrator"),
                                           ("plant.dynamic.friction_N=-0.1", "friction_N")])
def test_a_bad_dynamic_value_is_refused_by_name(make_cfg, override, key):
    with pytest.raises(InvalidValue, match=rf"plant\.dynamic\.{key}"):
        validate(make_cfg("plant=mujoco", override))


def test_mujocos_version_keys_only_the_stages_that_run_it(make_cfg, tmp_path):
    version = metadata.version("mujoco")
    twin = Resolver(make_cfg(f"cache.dir={tmp_path}"))
    dyn = Resolver(make_cfg("plant=mujoco", f"cache.dir={tmp_path}"))
    for r in (twin, dyn):
        r.key("trajectory"), r.key("dynamics"), r.key("sim_train")
    assert "mujoco" not in twin.versions_of("trajectory")
    assert dyn.versions_of("trajectory")["mujoco"] == version
    assert twin.versions_of("dynamics")["mujoco"] == version  # the probe runs MuJoCo anyway
    assert "mujoco" not in dyn.versions_of("sim_train")  # the CC simulator
    assert twin.key("sim_train") == dyn.key("sim_train")
    assert twin.key("trajectory") != dyn.key("trajectory")


def test_the_dynamics_stage_gives_three_responses_that_end_where_the_twin_does(make_cfg,
                                                                               tmp_path):
    cfg = make_cfg("stage=dynamics", "profile=smoke", "dynamics.duration_s=0.6",
                   f"cache.dir={tmp_path}")
    summary = from_entry(Resolver(cfg).ensure("dynamics"))
    steps, episodes = summary.steps, summary.episodes
    assert set(steps["engine"]) == {"mujoco_hung", "mujoco_rigid", "twin"}
    assert set(episodes["engine"]) == {"mujoco_hung", "mujoco_rigid"}
    twin_end = steps[steps["engine"] == "twin"][["x_mm", "y_mm", "z_mm"]].to_numpy()[-1]
    for _, ep in episodes.iterrows():  # the static tip each response settles to is the twin's
        final = ep[["final_x_mm", "final_y_mm", "final_z_mm"]].to_numpy(dtype=float)
        assert abs(final - twin_end).max() < 1e-9
    hung = episodes.set_index("engine").loc["mujoco_hung"]
    assert hung.string_mm == cfg.plant.dynamic.string_mm if cfg.plant.dynamic else 30.0
    assert 0.0 < hung.swing_hz < hung.swing_hz_estimate * 3


@pytest.mark.slow
def test_every_stage_runs_on_the_dynamic_twin(tmp_path):
    """``stage=all plant=mujoco`` end to end at test sizes: every data stage on MuJoCo (the
    tube quasi-static), every figure and table written apart from the twin's."""
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "pipeline", "stage=all", "profile=smoke",
                          "plant=mujoco", f"cache.dir={tmp_path / 'cache'}",
                          f"figures.out_dir={out}", f"hydra.run.dir={tmp_path / 'hydra'}"],
                         cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert run.returncode == 0, run.stderr[-3000:]
    written = {p.name for p in out.rglob("*")}
    assert {"results.md", "claims.csv", "fig07_trajectory.png", "fig10_foam.png",
            "fig11_collision.png", "fig_step_response.png", "index.html"} <= written
    for stage in ("hw_train", "trajectory", "payload", "foam", "collision"):
        manifests = list((tmp_path / "cache" / stage).glob("*/manifest.json"))
        assert manifests and all("mujoco" in json.loads(m.read_text())["versions"]
                                 for m in manifests), stage
