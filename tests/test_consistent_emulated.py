"""Readings item 22 in the pipeline (``consistent.reading=emulated``, make
consistent-emulated) at test sizes: the emulators' design of a wave run as cached stage
points, resumed after a kill, collected into the store, and a fresh cache resuming from
the committed store by key."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from hydra import compose, initialize_config_dir

from pipeline.engine.cache import ROOT
from pipeline.engine.config import register
from pipeline.results import consistent_emulated_run as cer

OBS = ROOT / "data/paper/observations.yaml"
ITEM21 = ROOT / "data/results/consistent_points.jsonl"
N_SEED, N_POINTS = 6, 3


def _files(tmp_path):
    """Wide tolerances (every point kept) and a seed store: item 21's first committed
    points cut to the smoke profile's 2 seeds (test data: what seeds the emulators)."""
    data = yaml.safe_load(OBS.read_text())
    for o in data["observations"]:
        o["sd_obs_frac"] = o["sd_disc_frac"] = 100.0
    (tmp_path / "obs.yaml").write_text(yaml.safe_dump(data))
    rows = [json.loads(line) for line in ITEM21.read_text().splitlines()[:N_SEED]]
    for r in rows:
        r["rms_mm"] = {k: v[:2] for k, v in r["rms_mm"].items()}
    (tmp_path / "seed.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))


def _overrides(tmp_path, cache: str, *extra) -> list[str]:
    out = tmp_path / "out"
    return ["profile=smoke", f"cache.dir={tmp_path / cache}", f"figures.out_dir={out}",
            f"consistent.observations={tmp_path / 'obs.yaml'}",
            f"consistent.points_out={tmp_path / 'seed.jsonl'}",
            f"consistent.emulated_points_out={out}/points.jsonl",
            f"consistent.emulated_members_out={out}/members",
            f"consistent.member_conf={tmp_path}/member",
            f"hydra.searchpath=[file://{tmp_path}]",
            f"consistent.points_per_wave={N_POINTS}", "consistent.max_waves=2",
            "consistent.members=2", *extra]


def _cfg(tmp_path, cache: str):
    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose(config_name="config", overrides=[
            *_overrides(tmp_path, cache), "consistent.reading=emulated"])


def _pipeline(args: list[str], popen: bool = False, multirun: bool = False):
    cmd = [sys.executable, "-m", "pipeline", *(["-m"] if multirun else []), "stage=consistent",
           "consistent.reading=emulated", *args]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    if popen:
        return subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=True)


def test_reading_is_checked_and_item21_stays_the_default(tmp_path):
    _files(tmp_path)
    cfg = _cfg(tmp_path, "cache")
    assert cer.emulated(cfg)
    cfg.consistent.reading = "item21"
    assert not cer.emulated(cfg)
    cfg.consistent.reading = "emulators"
    with pytest.raises(ValueError, match="valid: item21, emulated"):
        cer.emulated(cfg)


def test_a_points_values_are_the_drivers_design_memoised_by_the_seed_runs(tmp_path):
    from pipeline.engine.runner import Resolver
    from pipeline.results import consistent_emulated as ce
    from pipeline.results import consistent_match as cm

    _files(tmp_path)
    cfg = _cfg(tmp_path, "cache")
    s = cer.setup(cfg)
    x, rms, source = ce.load_runs(s, (tmp_path / "seed.jsonl",))
    waves = ce.match(s, x, rms, source, until=1, n_design=N_POINTS, max_waves=2)
    driver = [json.loads(line)["values"] for line in ce.design_lines(s, waves[0])]
    assert cer.design(cfg, 1) == driver and cer.point_values(cfg, 1, 2) == driver[2]
    with pytest.raises(ValueError, match="no design point 3 of wave 1"):
        cer.point_values(cfg, 1, N_POINTS)

    def key(c) -> str:
        return Resolver(cm.point_cfg(c, 1, 0)).key("consistent")

    before = key(cfg)
    item21 = _cfg(tmp_path, "cache")
    item21.consistent.reading = "item21"
    assert key(item21) != before  # the two readings' points never share a key
    # the design is memoised by the seed store's text: the same text is not fitted again,
    # a changed seed run is (with every candidate kept the design itself stays the same)
    misses = cer._design.cache_info().misses
    assert key(_cfg(tmp_path, "cache")) == before
    assert cer._design.cache_info().misses == misses
    seed = tmp_path / "seed.jsonl"
    rows = [json.loads(line) for line in seed.read_text().splitlines()]
    rows[0]["rms_mm"] = {k: [3 * v for v in vs] for k, vs in rows[0]["rms_mm"].items()}
    seed.write_text("".join(json.dumps(r) + "\n" for r in rows))
    key(_cfg(tmp_path, "cache"))
    assert cer._design.cache_info().misses == misses + 1


@pytest.mark.slow
def test_waves_run_as_cached_points_resume_after_a_kill_and_from_the_store(tmp_path):
    """Wave 1's design points (the emulators' over the seed store) as a multirun, killed
    after its first point and run again; the collecting run (members pending) writes the
    store and the report; a fresh cache reads every point from the store. Slow: about
    85 s on 2 busy cores (five pipeline processes)."""
    _files(tmp_path)
    cfg = _cfg(tmp_path, "cache")
    assert cer.wave_points(cfg, 1) == list(range(N_POINTS))
    values = cer.design(cfg, 1)
    assert len(values) == N_POINTS and len({json.dumps(v) for v in values}) == N_POINTS
    cache = tmp_path / "cache"
    run = [*_overrides(tmp_path, "cache"), "jobs=1", "consistent.wave=1",
           f"consistent.index={','.join(map(str, range(N_POINTS)))}", "hydra/launcher=basic"]
    proc = _pipeline(run, popen=True, multirun=True)
    deadline = time.time() + 120
    while time.time() < deadline and not list(cache.glob("consistent/*/manifest.json")):
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = {p.parent.name: p.stat().st_mtime for p in cache.glob("consistent/*/manifest.json")}
    assert 1 <= len(done) < N_POINTS, "killed after its first point"
    again = _pipeline(run, multirun=True)
    log = again.stdout + again.stderr
    for key, mtime in done.items():  # the points computed before the kill are reused
        assert (cache / "consistent" / key / "manifest.json").stat().st_mtime == mtime
        assert f"cached {key}" in log
    assert cer.wave_points(cfg, 1) == [], log[-2000:]
    # the wide tolerances leave the emulators' variance small: wave 1 stops the match
    assert cer.wave_points(cfg, 2) is None and cer.design(cfg, 2) is None
    _pipeline([*_overrides(tmp_path, "cache"), "consistent.members_pending=true"])
    out = tmp_path / "out"
    rows = [json.loads(line) for line in (out / "points.jsonl").read_text().splitlines()]
    assert [(r["wave"], r["index"]) for r in rows] == [(1, i) for i in range(N_POINTS)]
    assert [r["values"] for r in rows] == values
    assert all(len(v) == 2 for r in rows for v in r["rms_mm"].values())
    md = (out / "consistent_emulated.md").read_text()
    assert f"{N_POINTS} of this reading's waves" in md
    assert sorted(p.name for p in (tmp_path / "member").glob("e*.yaml")) == [
        "e01.yaml", "e02.yaml"]
    assert not list((out / "members").glob("e*.csv")) and not (cache / "sim_train").exists()
    # a fresh clone (an empty cache): every point read from the committed store by key
    fresh = _cfg(tmp_path, "cache2")
    assert cer.wave_points(fresh, 1) == []
    first = (out / "points.jsonl").read_bytes()
    _pipeline([*_overrides(tmp_path, "cache2"), "consistent.members_pending=true"])
    assert (out / "points.jsonl").read_bytes() == first
    assert len(list((tmp_path / "cache2").glob("consistent/*/manifest.json"))) == 1


@pytest.mark.slow
def test_make_consistent_emulated_runs_waves_members_and_the_collect(tmp_path):
    """`make consistent-emulated` at the smoke sizes: wave 1's 3 points, 2 members' claim
    stages, the collect; again on an empty cache, nothing runs and the outputs are the
    same bytes."""
    _files(tmp_path)
    out = tmp_path / "out"

    def make(cache: str) -> subprocess.CompletedProcess:
        extra = " ".join(a for a in _overrides(tmp_path, cache) if not a.startswith("profile="))
        run = subprocess.run(["make", "consistent-emulated", "CONSISTENT_PROFILE=smoke",
                              f"EXTRA={extra}"], cwd=ROOT, capture_output=True, text=True)
        assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
        return run

    run = make("cache")
    assert "wave 1: 3 of its 3 points to run" in run.stderr
    assert "wave 2: the match has stopped" in run.stderr and "2 members to run" in run.stderr
    for m in ("e01", "e02"):
        assert (tmp_path / "member" / f"{m}.yaml").read_text().startswith("# @package _global_")
        assert len((out / "members" / f"{m}.csv").read_text().splitlines()) > 1
    md = (out / "consistent_emulated.md").read_text()
    head = md.split("## Headline", 1)[1].split("\n## ", 1)[0]
    assert "- With emulators (readings item 22): 3 runs of its own in " in head
    assert "- Over the consistent twins by emulators (2 of 2 members run): " in head
    assert "\n## Over the consistent twins by emulators\n" in md  # the members' section
    names = ("points.jsonl", "consistent_emulated.csv", "members/e01.csv")
    first = {n: (out / n).read_bytes() for n in names}
    again = make("cache2")
    assert "wave 1: 0 of its 3 points to run" in again.stderr and "0 members to run" in again.stderr
    assert not (tmp_path / "cache2" / "sim_train").exists()
    for n in names:
        assert (out / n).read_bytes() == first[n], n


def test_the_interior_test_wants_every_number_and_ratio_inside_and_a_close_run():
    """Readings item 23: each number and each robot's square/circle ratio inside the kept
    runs' 5-95 % range, and a kept run with every I at most 1.5."""
    from types import SimpleNamespace

    from pipeline.results.consistent_emulated_report import interior

    ids = ["payload_circle_kmoc", "payload_square_kmoc", "nitinol_circle_kmoc",
           "nitinol_square_kmoc"]
    s = SimpleNamespace(ids=ids, z=np.array([0.68, 0.53, 1.22, 2.14]), pairs=[(0, 1), (2, 3)])
    rng = np.random.default_rng(0)
    centre = s.z * rng.uniform(0.5, 1.5, (200, 4))  # a cloud around the paper's numbers
    rms = [np.repeat(centre[:, j:j + 1], 3, axis=1) for j in range(4)]
    keep, close = np.ones(200, bool), np.full((200, 4), 1.0)
    assert ": yes;" in interior(s, rms, keep, close, "all")
    assert "runs with every I at most 1.5: 0." in interior(s, rms, keep, close + 1, "all")
    # the tube's square tied to its circle: the ratio 1.75 is outside, the numbers inside
    rms[3] = rms[2] * 1.1
    line = interior(s, rms, keep, close, "tied")
    assert ": no;" in line and "nitinol square/circle 1.75 outside" in line
    assert "payload square/circle 0.78 in" in line
    assert interior(s, rms, ~keep, close, "none").endswith("no run kept.")
