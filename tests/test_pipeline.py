"""Stages through the cache: outputs, cache hits, what a change recomputes, sweeps."""

import subprocess
import sys

import pandas as pd
import pytest

from madqn.record import read_metadata, read_steps
from pipeline.engine.context import canonical
from pipeline.engine.runner import Resolver
from pipeline.results.stage_frames import from_entry, from_mcap
from tests.conftest import ROOT

TINY = ("seeds=2", "sim_train.episodes=2", "hw_train.episodes=2")


def test_sim_train_outputs_and_cache_hit(make_cfg, tmp_path):
    cfg = make_cfg(*TINY, f"cache.dir={tmp_path}")
    entry = Resolver(cfg).ensure("sim_train")
    for name in ("run.mcap", "summary.parquet", "episodes.parquet", "madqn.pt", "dqn.pt",
                 "manifest.json"):
        assert (entry.path / name).exists(), name
    s = from_entry(entry)
    assert set(s.steps.condition) == {"madqn", "dqn"} and set(s.steps.seed) == {0, 1}
    assert (s.episodes.groupby(["condition", "seed"]).size() == 2).all()
    meta = read_metadata(entry.path / "run.mcap")
    assert meta["stage"] == "sim_train" and meta["cache_key"] == entry.key
    assert meta["source"] == "cc" and meta["config"]["sim_train"]["episodes"] == 2
    # the MCAP log and the parquet summary are the same data
    stage, again = from_mcap(entry.path / "run.mcap")
    assert stage == "sim_train"
    pd.testing.assert_frame_equal(again.steps, s.steps)
    pd.testing.assert_frame_equal(again.episodes, s.episodes)
    mtime = (entry.path / "manifest.json").stat().st_mtime
    again_entry = Resolver(cfg).ensure("sim_train")
    assert again_entry.path == entry.path
    assert (entry.path / "manifest.json").stat().st_mtime == mtime


def test_key_changes_only_with_what_a_stage_reads(make_cfg, tmp_path):
    def key(*extra):
        return Resolver(make_cfg(*TINY, f"cache.dir={tmp_path}", *extra)).key("sim_train")

    k = key()
    assert key("trajectory.lead_in_steps=7") == k  # sim_train does not read it
    assert key("plant.port=1234") == k  # volatile
    assert key("sim_train.episodes=3") != k
    assert key("agent.lr=0.001") != k
    assert key("seeds=3") != k
    assert key("jobs=1") == k


def test_upstream_closure_and_keys_chain(make_cfg, tmp_path):
    r = Resolver(make_cfg(f"cache.dir={tmp_path}"))
    order = r.upstream_closure("all")
    assert set(order) == {"sim_train", "hw_train", "trajectory", "payload", "foam", "collision",
                          "nitinol", "shield_sweep", "jacobian", "dynamics"}
    assert order.index("hw_train") < order.index("trajectory")
    k = r.key("trajectory")
    r2 = Resolver(make_cfg(f"cache.dir={tmp_path}", "hw_train.episodes=50"))
    assert r2.key("trajectory") != k  # an upstream change reaches downstream keys
    assert r2.key("sim_train") == r.key("sim_train")
    r3 = Resolver(make_cfg(f"cache.dir={tmp_path}", "scene.rod.rod_ramp_s=3.0"))
    assert r3.key("collision") != r.key("collision")  # the rod is the collision stage's
    assert r3.key("trajectory") == k and r3.key("hw_train") == r.key("hw_train")
    r4 = Resolver(make_cfg(f"cache.dir={tmp_path}", "scene.gravity=[0,0,1]"))
    assert r4.key("trajectory") != k  # gravity reaches every twin stage


def test_canonical_frames_are_order_free():
    a = pd.DataFrame({"b": [1, 2], "a": [0.5, 1.5]})
    assert list(canonical(a).columns) == ["a", "b"]
    assert canonical(a)["b"].dtype == "int64"


def _pipeline(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "pipeline", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("launcher", ["basic", "joblib", "submitit_local"])
def test_multirun_sweep_with_launchers(tmp_path, launcher):
    out = _pipeline("-m", "stage=sim_train", "seeds=1", "sim_train.episodes=1",
                    "seed=0,1", f"cache.dir={tmp_path}", f"hydra/launcher={launcher}",
                    f"hydra.sweep.dir={tmp_path}/multirun")
    assert out.returncode == 0, out.stderr[-2000:]
    entries = [p for p in (tmp_path / "sim_train").iterdir() if (p / "manifest.json").exists()]
    assert len(entries) == 2  # one cache entry per sweep point
    steps = [read_steps(e / "run.mcap") for e in entries]
    assert {int(s.seed.iloc[0]) for s in steps} == {0, 1}
