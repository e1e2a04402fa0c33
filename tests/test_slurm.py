"""Sweeps submitted to a real SLURM cluster through Hydra's submitit launcher.

They need a cluster: the checkout's own (`make slurm-up`, found through .slurm/) or the one
SLURM_CONF names. Without one they skip, saying why; with REQUIRE_SLURM=1 (set by .ci/run)
they fail instead.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
LOCAL = Path(os.environ.get("SLURM_LOCAL_DIR", ROOT / ".slurm"))
# a cheap point: one seed, one training episode, one short path
POINT = ("stage=trajectory", "profile=smoke", "jobs=1", "seeds=1", "hw_train.episodes=1",
         "trajectory.shapes=[circle]")
LEAD_IN = (4, 6)  # two sweep points that share their hw_train entry
CLOCK = ["wall_s"]  # how long an episode took: the one column allowed to differ


def cluster_env() -> dict[str, str]:
    """The environment of a client of the cluster: SLURM_CONF, sacct, the checkout's code."""
    env = dict(os.environ)
    if "SLURM_CONF" not in env and (LOCAL / "run" / "slurmctld.pid").exists():
        env["SLURM_CONF"] = str(LOCAL / "slurm.conf")
        env["PATH"] = f"{LOCAL / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    # jobs inherit this environment (sbatch --export=ALL): they import this checkout
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def _unavailable(reason: str) -> None:
    if os.environ.get("REQUIRE_SLURM"):
        pytest.fail(f"REQUIRE_SLURM is set but {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def cluster() -> dict[str, str]:
    if shutil.which("sbatch") is None or shutil.which("sinfo") is None:
        _unavailable("SLURM is not installed (apt-get install -y slurm-wlm munge)")
    env = cluster_env()
    out = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True,
                         timeout=30)
    states = out.stdout.split()
    if out.returncode != 0 or not any(s.startswith(("idle", "mixed")) for s in states):
        said = (out.stderr.strip().splitlines() or [" ".join(states) or "no nodes"])[-1]
        _unavailable(f"no SLURM cluster with an idle node answers (make slurm-up): {said}")
    return env


def _multirun(env: dict[str, str], tmp_path: Path, *overrides: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "pipeline", "-m", *overrides, "hydra/launcher=slurm",
         f"hydra.sweep.dir={tmp_path}/multirun", "hydra.launcher.timeout_min=10"],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _entries(cache: Path, stage: str) -> dict[str, Path]:
    return {p.name: p for p in (cache / stage).iterdir() if (p / "manifest.json").exists()}


def test_cluster_sweep_equals_local_run(cluster, make_cfg, tmp_path):
    from pipeline.engine.cache import Entry
    from pipeline.engine.runner import Resolver
    from pipeline.results.stage_frames import from_entry

    sweep = "trajectory.lead_in_steps=" + ",".join(map(str, LEAD_IN))
    proc = _multirun(cluster, tmp_path, *POINT, sweep, f"cache.dir={tmp_path}/cluster")
    # the same points run locally while the cluster works
    for n in LEAD_IN:
        Resolver(make_cfg(*POINT, f"trajectory.lead_in_steps={n}",
                          f"cache.dir={tmp_path}/local")).ensure("trajectory")
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err[-3000:]
    for stage, n in (("trajectory", 2), ("hw_train", 1)):  # one upstream entry, shared
        cluster_entries = _entries(tmp_path / "cluster", stage)
        local_entries = _entries(tmp_path / "local", stage)
        assert len(cluster_entries) == n and set(cluster_entries) == set(local_entries)
        for key, path in cluster_entries.items():
            remote = from_entry(Entry(stage, key, path))
            here = from_entry(Entry(stage, key, local_entries[key]))
            pd.testing.assert_frame_equal(remote.steps, here.steps)
            pd.testing.assert_frame_equal(remote.episodes.drop(columns=CLOCK),
                                          here.episodes.drop(columns=CLOCK))
    logs = sorted((tmp_path / "multirun" / ".submitit").glob("*/*_log.out"))
    assert len(logs) == 2 and all("[trajectory] done" in p.read_text() for p in logs)


def test_failed_job_reports_stage_error_and_log_path(cluster, tmp_path):
    # a robot server that does not answer: the stage fails on the node, before computing
    proc = _multirun(cluster, tmp_path, "stage=hw_train", "profile=smoke", "jobs=1",
                     "seeds=1", "plant=remote", "plant.port=9", "plant.connect_timeout_s=1",
                     f"cache.dir={tmp_path}/cache")
    _, err = proc.communicate(timeout=300)
    assert proc.returncode != 0
    assert re.search(r"stage hw_train failed in SLURM job \d+", err), err[-3000:]
    assert "ConnectionError: cannot reach the robot server at 127.0.0.1:9" in err
    assert "madqn/hardware/client.py" in err  # the stage's traceback, not only submitit's
    log = Path(re.search(r"job log \(stage output\): (\S+)", err).group(1))
    # the stage asks the robot for its identity before its cache key: it fails there
    assert log.is_file() and "[hw_train] computing" not in log.read_text()
    errors = Path(re.search(r"job errors: (\S+)", err).group(1))
    assert "ConnectionError" in errors.read_text()


def _locked_compute(cache_dir: str, log: str) -> dict:
    """A cluster job: ask the cache for one entry; computing it lasts until both jobs asked."""
    from pipeline.engine.cache import Cache

    job = os.environ["SLURM_JOB_ID"]
    asked = Path(log).with_suffix(".asked")

    def compute(tmp: Path) -> dict:
        with open(log, "a") as f:
            f.write(f"computing in job {job}\n")
        t0 = time.time()  # hold the lock until the other job asks too (it may start late)
        while asked.read_text().count("asked") < 2 and time.time() - t0 < 120:
            time.sleep(0.2)
        time.sleep(2.0)  # from asking to waiting on the lock
        return {"job": job}

    asked_s = time.time()
    with open(asked, "a") as f:
        f.write(f"asked in job {job}\n")
    entry = Cache(cache_dir).get_or_compute("upstream", "key", compute)
    return {"asked_s": asked_s, "returned_s": time.time(), "computed_by": entry.manifest["job"]}


def test_cache_lock_holds_across_cluster_jobs(cluster, tmp_path, monkeypatch):
    import submitit

    for k in ("SLURM_CONF", "PATH"):
        if k in cluster:
            monkeypatch.setenv(k, cluster[k])
    # the job unpickles _locked_compute from this module, imported by pytest as test_slurm
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join((str(ROOT / "tests"), cluster["PYTHONPATH"])))
    monkeypatch.chdir(ROOT)
    executor = submitit.AutoExecutor(folder=tmp_path / "submitit", cluster="slurm")
    executor.update_parameters(timeout_min=5, cpus_per_task=1, mem_gb=1)
    log = tmp_path / "computations.txt"
    jobs = executor.map_array(_locked_compute, [str(tmp_path / "cache")] * 2, [str(log)] * 2)
    results = [j.result() for j in jobs]
    # both asked before the first got its entry: the second waited on the lock
    assert max(r["asked_s"] for r in results) < min(r["returned_s"] for r in results)
    assert log.read_text().count("computing") == 1
    assert len({r["computed_by"] for r in results}) == 1


# without a cluster: the launcher config and the failure report


def test_slurm_launcher_config_composes():
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from pipeline.engine.config import register

    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="config", return_hydra_config=True,
                      overrides=["hydra/launcher=slurm", "jobs=3", "stage=trajectory",
                                 "hydra.launcher.partition=cpu"])
    launcher = OmegaConf.to_container(cfg.hydra.launcher, resolve=False)
    assert cfg.hydra.launcher.cpus_per_task == 3 and launcher["partition"] == "cpu"
    assert cfg.hydra.launcher.name == "pipeline-trajectory"
    assert cfg.hydra.callbacks.cluster_report._target_ == "pipeline.engine.launcher.ClusterReport"


def test_failure_report_holds_traceback_and_logs(monkeypatch):
    from hydra.core.utils import JobReturn, JobStatus
    from omegaconf import OmegaConf

    from pipeline.engine.launcher import ClusterReport, describe_failure

    def stage():
        raise ValueError("no foam at 3 mm")

    try:
        stage()
    except ValueError as e:
        error = e
    report = describe_failure(error, "foam", ["seed=1"], "7_1", "node3", "/l/7_1.out",
                              "/l/7_1.err")
    assert report.startswith("stage foam failed in SLURM job 7_1 on node3 (overrides: seed=1)")
    assert "in stage\n" in report and "ValueError: no foam at 3 mm" in report
    assert report.endswith("job log (stage output): /l/7_1.out\njob errors: /l/7_1.err")
    # outside a submitit job the callback leaves the stage's own error alone
    monkeypatch.delenv("SUBMITIT_EXECUTOR", raising=False)
    ret = JobReturn(status=JobStatus.FAILED, _return_value=error)
    ClusterReport().on_job_end(OmegaConf.create({"stage": {"name": "foam"}}), ret)
    assert ret._return_value is error
