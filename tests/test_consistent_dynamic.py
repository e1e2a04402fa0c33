"""The dynamic family's match (readings item 23, ``plant=mujoco consistent=dynamic``): its
inputs beside item 21's, the numerics rule of docs/models.md, its members' ids and files
apart from the quasi-static family's, the plant it needs, and one design point end to end
(make check)."""

import json
import subprocess
import sys

import pytest
from hydra import compose, initialize_config_dir

from madqn.robot.mujoco_model import DynamicParams
from madqn.robot.twin import NylonParams
from pipeline.engine.cache import ROOT
from pipeline.engine.config import register
from pipeline.results import consistent_emulated_run as cer
from pipeline.results import consistent_match as cm

DYNAMIC = ("damping_Nmm_s_per_rad", "swing_damping_Nmm_s_per_rad", "friction_N", "string_mm")


def _cfg(*overrides):
    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose(config_name="config", overrides=["profile=smoke", *overrides])


def test_the_family_adds_the_dynamic_inputs_over_their_documented_ranges():
    quasi = [i.name for i in cm.inputs(_cfg())]
    cfg = _cfg("plant=mujoco", "consistent=dynamic")
    ins = {i.name: i for i in cm.inputs(cfg)}
    assert list(ins) == [*quasi, *DYNAMIC]  # item 21's inputs first, in their order
    assert (ins["damping_Nmm_s_per_rad"].low, ins["damping_Nmm_s_per_rad"].high) == (0.05, 0.5)
    assert ins["damping_Nmm_s_per_rad"].log and not ins["string_mm"].log
    assert (ins["string_mm"].low, ins["string_mm"].high) == (10.0, 50.0)
    # every default of the dynamic twin lies inside its range
    for name in DYNAMIC:
        assert ins[name].low <= getattr(DynamicParams(), name) <= ins[name].high, name
    assert cm.dynamic_family(cfg) and not cm.dynamic_family(_cfg())
    c = cfg.consistent
    assert c.points_out.startswith("data/results/dynamic/")
    assert c.members_out != _cfg().consistent.members_out


def test_the_fine_step_is_set_where_the_convergence_test_did_not_pass_the_default():
    cfg = _cfg("plant=mujoco", "consistent=dynamic")
    values = {i.name: i.low for i in cm.inputs(cfg)}  # the lightest disks, lowest damping
    step = "plant.dynamic.timestep_s"
    assert cm.settings(cfg, values)[step] == 1.25e-4
    assert cm.apply(cfg, values).plant.dynamic.timestep_s == 1.25e-4
    heavy = dict(values, disk_g=NylonParams().disk_g)  # the default robot's disks
    damped = dict(values, damping_Nmm_s_per_rad=DynamicParams().damping_Nmm_s_per_rad)
    for v in (heavy, damped):
        assert step not in cm.settings(cfg, v)
        assert cm.apply(cfg, v).plant.dynamic.timestep_s == DynamicParams().timestep_s
    assert cm.settings(cfg, values)["plant.dynamic.string_mm"] == 10.0


def test_members_are_named_apart_and_their_files_say_how_to_run_them():
    cfg = _cfg("plant=mujoco", "consistent=dynamic")
    assert cm.member_id(cfg, "m", 3) == "dm03" and cm.member_id(_cfg(), "m", 3) == "m03"
    assert cm.member_id(cfg, cer.MEMBER_PREFIX, 1) == "de01"
    values = {i.name: i.low for i in cm.inputs(cfg)}
    text = cer.member_yaml(cfg, {"id": "de01", "wave": 1, "index": 4, "values": values})
    assert "plant=mujoco consistent=dynamic +member=de01" in text
    assert "plant=mujoco" not in cm.member_yaml(
        _cfg(), {"id": "m01", "wave": 1, "index": 0,
                 "values": {i.name: i.low for i in cm.inputs(_cfg())}})


@pytest.mark.parametrize("overrides", [("plant=mujoco",), ("consistent=dynamic",)])
def test_a_family_on_the_other_plant_is_refused(overrides):
    with pytest.raises(ValueError, match="plant=mujoco and consistent=dynamic"):
        cm.inputs(_cfg(*overrides))


@pytest.mark.slow  # make check: one design point on the dynamic twin (about 35 s)
def test_a_design_point_runs_on_the_dynamic_twin(tmp_path):
    run = subprocess.run(
        [sys.executable, "-m", "pipeline", "stage=consistent", "plant=mujoco",
         "consistent=dynamic", "profile=smoke", "consistent.wave=1", "consistent.index=0",
         f"cache.dir={tmp_path}", f"consistent.points_out={tmp_path}/points.jsonl"],
        cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-3000:]
    (manifest,) = (tmp_path / "consistent").glob("*/manifest.json")
    meta = json.loads(manifest.read_text())["meta"]
    assert set(DYNAMIC) <= set(meta["values"])
    assert sorted(meta["rms_mm"]) == sorted(cm.observations(_cfg())["ids"])
    assert all(0 < v < 50 for seeds in meta["rms_mm"].values() for v in seeds)
