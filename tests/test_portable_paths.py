"""The same per-seed bytes under the default CPU paths and every portable path this host
can force (numpy's baseline ufuncs, numba's generic target, ATen's default kernels, MKL's
SSE4.2 branch, glibc's libm without its FMA variants): a stage set run in subprocesses,
its frames compared byte for byte.

The wall clock (``wall_s``) is the one column a host may change. Forcing paths on one
host cannot stand in for another vendor's CPU (MKL's Intel and non-Intel branches ignore
these variables); the byte comparison of ``make check`` against the committed results is
the cross-host test.
"""

import os
import subprocess
import sys

import pandas as pd
import pytest

from tests.conftest import ROOT

# one small stage set: hw_train (the learner on the twin, shielded) and foam (the
# trained policy and both KMOCs on the twin in its foam contact)
STAGE = ("stage=foam", "profile=smoke", "seeds=1", "hw_train.episodes=1", "foam.repeats=1",
         "agent.hidden=[24,13]", "baseline_dqn.hidden=[24,13]",  # odd widths: leftover lanes
         "foam.points_mm=[]", "foam.lines.y10.duration_s=1.0",
         "foam.lines.y12.duration_s=1.0", "trajectory.lead_in_steps=2", "jobs=1")
WALL_CLOCK = ("wall_s",)
FORCED = {
    "ATEN_CPU_CAPABILITY": "default",
    "NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4",
    "NUMBA_CPU_NAME": "generic",
    "MKL_ENABLE_INSTRUCTIONS": "SSE4_2",
}
PATHS = {"default": {}, **{k: {k: v} for k, v in FORCED.items()}, "all": dict(FORCED)}
# glibc's libm picks FMA variants of exp, log, sin, pow, ... on CPUs that have FMA, and
# their last bits differ from the plain ones; this turns them off (and AVX2/AVX-512 with
# them): the run's path calls none of them (madqn.kernels.fdlibm, IEEE sqrt, products)
GLIBC = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX512F,-AVX2,-FMA"}
ENVS = {**PATHS, "glibc_no_fma": GLIBC}


def _frames_bytes(cache_dir) -> dict[str, bytes]:
    """Each stage's steps and episodes (wall clock aside) as CSV bytes at full precision."""
    out = {}
    for summary in sorted(cache_dir.glob("*/*/summary.parquet")):
        stage = summary.parent.parent.name
        for name in ("summary", "episodes"):
            frame = pd.read_parquet(summary.with_name(f"{name}.parquet"))
            frame = frame.drop(columns=[c for c in WALL_CLOCK if c in frame.columns])
            frame = frame.sort_values(sorted(frame.columns)).reset_index(drop=True)
            out[f"{stage}/{name}"] = frame.to_csv(index=False, float_format="%.17g").encode()
    return out


def _run(path: str, tmp_path, stage: tuple[str, ...] = STAGE,
         expect: tuple[str, ...] = ("hw_train/summary", "foam/summary")) -> dict[str, bytes]:
    env = {k: v for k, v in os.environ.items() if k not in FORCED and k not in GLIBC}
    env.update(ENVS[path])
    cache = tmp_path / path
    out = subprocess.run([sys.executable, "-m", "pipeline", *stage, f"cache.dir={cache}",
                          f"hydra.run.dir={cache}/hydra"], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    frames = _frames_bytes(cache)
    assert set(expect) <= set(frames), sorted(frames)
    return frames


@pytest.fixture(scope="module")
def default_frames(tmp_path_factory):
    return _run("default", tmp_path_factory.mktemp("paths"))


@pytest.mark.parametrize("path", [p for p in PATHS if p != "default"])
def test_forced_path_writes_the_default_bytes(path, default_frames, tmp_path):
    frames = _run(path, tmp_path)
    assert frames.keys() == default_frames.keys()
    differ = [k for k in frames if frames[k] != default_frames[k]]
    assert not differ, f"{path}: {differ} differ from the default paths' bytes"


def test_frames_bytes_see_a_change(default_frames):
    """The comparison can fail: one changed last bit changes the bytes."""
    frame = pd.read_csv(pd.io.common.BytesIO(default_frames["foam/summary"]))
    col = "tip_x_mm"
    bumped = frame.copy()
    bumped.loc[0, col] = float(pd.Series([frame.loc[0, col]]).add(1e-15 * abs(
        frame.loc[0, col]) + 1e-300).iloc[0])
    assert bumped.to_csv(index=False, float_format="%.17g") != frame.to_csv(
        index=False, float_format="%.17g")


# the dynamic twin: the policy trained and tracking on MuJoCo (its C code calls libm)
MUJOCO_STAGE = ("stage=trajectory", "plant=mujoco", "profile=smoke", "seeds=1",
                "hw_train.episodes=1", "trajectory.lead_in_steps=2",
                "trajectory.paths.circle.loops=0.02", "trajectory.paths.square.loops=0.02",
                "trajectory.paths.infinity.loops=0.02", "jobs=1")


@pytest.mark.slow
def test_the_dynamic_twin_writes_the_same_bytes_on_every_forced_path(tmp_path):
    expect = ("hw_train/summary", "trajectory/summary")
    default = _run("default", tmp_path / "d", MUJOCO_STAGE, expect)
    forced = _run("all", tmp_path / "f", MUJOCO_STAGE, expect)
    assert [k for k in forced if forced[k] != default[k]] == []


@pytest.mark.slow
def test_glibcs_libm_without_fma_writes_the_default_bytes(default_frames, tmp_path):
    """sin, cos, exp and atan2 on the run's path are madqn.kernels.fdlibm's, the powers
    products or IEEE sqrt, so glibc's choice of its libm variants by CPU changes no byte."""
    frames = _run("glibc_no_fma", tmp_path)
    assert [k for k in frames if frames[k] != default_frames[k]] == []
