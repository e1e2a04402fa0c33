"""The history match's pipeline side (readings item 21): the observations file's isolation,
the inputs' settings, members as override files, the tables' columns, and the stage end
to end at test sizes, resumed after a kill."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from pipeline.engine.cache import ROOT
from pipeline.engine.config import register
from pipeline.results import consistent, tables
from pipeline.results import consistent_match as cm

OBS = ROOT / "data/paper/observations.yaml"


def _cfg(*overrides):
    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose(config_name="config", overrides=["profile=smoke", *overrides])


def test_observations_are_the_papers_kmoc_numbers_and_nothing_else():
    reported = yaml.safe_load((ROOT / "data/paper/reported.yaml").read_text())
    entries = yaml.safe_load(OBS.read_text())["observations"]
    assert [e["z_mm"] for e in entries] == [0.68, 0.53, 1.22, 2.14]
    for e in entries:
        node = reported
        for part in e["reported"].split("."):
            node = node[part]
        assert node == e["z_mm"] and ".kmoc." in e["reported"]  # KMOC's, not MADQN's
        assert e["section"] and e["figure"] and e["sd_obs_frac"] > 0 and e["sd_disc_frac"] > 0
    obs = cm.observations(_cfg())
    np.testing.assert_allclose(obs["var_obs"], (0.1 * obs["z"]) ** 2)
    # the match reads this file and no other of the paper's numbers
    for module in ("pipeline/results/consistent_match.py", "pipeline/results/consistent.py",
                   "madqn/history_match.py", "pipeline/stages/consistent.py"):
        text = (ROOT / module).read_text()
        assert "reported.yaml" not in text and "load_reported" not in text.replace(
            "paper.load_reported()", "")  # the members' tables, not the match, read it
        assert "claims.yaml" not in text


def test_observations_file_is_the_one_read(tmp_path):
    data = yaml.safe_load(OBS.read_text())
    data["observations"][0]["z_mm"] = 9.0
    path = tmp_path / "obs.yaml"
    path.write_text(yaml.safe_dump(data))
    assert cm.observations(_cfg(f"consistent.observations={path}"))["z"][0] == 9.0


def test_settings_share_one_latency_and_noise_and_turn_gravity_into_a_vector():
    cfg = _cfg()
    values = {inp.name: inp.low for inp in cm.inputs(cfg)}
    values.update(latency_ms=50.0, noise_mm=0.07, gravity_deg=30.0)
    s = cm.settings(cfg, values)
    assert s["effects.params.latency_ms"] == s["nitinol.robot.latency_ms"] == 50.0
    assert s["effects.params.noise_mm"] == s["nitinol.robot.noise_mm"] == 0.07
    np.testing.assert_allclose(s["scene.gravity"], [0.5, np.sqrt(3) / 2, 0.0])
    out = cm.apply(cfg, values)
    assert out.trajectory.paths.infinity.period_s == values["path_period_s"]
    assert out.baseline_kmoc.z_weight == 0.0 and out.nitinol.robot.k_cable_N_per_mm == 30.0
    # every input's range is its documented one (log where it spans a decade)
    ins = {i.name: i for i in cm.inputs(cfg)}
    assert (ins["k_cable_N_per_mm"].low, ins["k_cable_N_per_mm"].high) == (0.3, 60.0)
    assert ins["k_cable_N_per_mm"].log and not ins["latency_ms"].log
    assert (ins["latency_ms"].low, ins["latency_ms"].high) == (0.0, 100.0)


def test_the_tube_delays_its_pulls_by_the_loop_latency():
    from madqn.plant import make_plant

    plain, late = make_plant("nitinol"), make_plant("nitinol", latency_ms=50.0)
    for p in (plain, late):
        p.reset(seed=0)
    a = plain.step(np.array([0.5, 0.0])).true_tip_mm
    b0 = late.step(np.array([0.5, 0.0])).true_tip_mm
    b1 = late.step(np.array([0.5, 0.0])).true_tip_mm
    assert np.linalg.norm(b0 - a) > 0.1  # one period late: still straight
    np.testing.assert_allclose(b1, a, atol=1e-6)


def test_a_member_file_composes_as_the_match_merges_it(tmp_path):
    cfg = _cfg()  # an id apart from the committed members of conf/member/
    ins = cm.inputs(cfg)
    unit = np.full(len(ins), 0.25)
    member = {"id": "t01", "wave": 1, "index": 3, "unit": unit,
              "values": {i.name: float(i.scale(np.array(0.25))) for i in ins}}
    (tmp_path / "member").mkdir()
    (tmp_path / "member" / "t01.yaml").write_text(cm.member_yaml(cfg, member))
    composed = _cfg("+member=t01", f"hydra.searchpath=[file://{tmp_path}]")
    merged = cm.member_cfg(cfg, member)
    for key in ("robot", "effects", "scene", "nitinol", "trajectory", "baseline_kmoc",
                "consistent"):
        assert OmegaConf.to_container(composed[key]) == OmegaConf.to_container(merged[key])
    assert composed.consistent.member == "t01"
    assert composed.robot.params.k_cable_N_per_mm == pytest.approx(ins[4].scale(0.25))


def _members(tmp_path, verdict_values):
    """Two members from the committed per-seed table, the second with the stabilisation
    episode set to ``verdict_values``."""
    base = pd.read_csv(ROOT / "data/results/per_seed.csv")
    claim = "sim_train: MADQN's return stabilises around episodes 60-70"
    other = base.copy()
    other.loc[(other["kind"] == "claim") & (other["claim"] == claim), "value"] = verdict_values
    base.to_csv(tmp_path / "m01.csv", index=False)
    other.to_csv(tmp_path / "m02.csv", index=False)
    pd.DataFrame([{"id": "m01", "wave": 1, "index": 0, "noise_mm": 0.05, "unit_noise_mm": 0.0},
                  {"id": "m02", "wave": 1, "index": 1, "noise_mm": 0.15,
                   "unit_noise_mm": 0.67}]).to_csv(tmp_path / "members.csv", index=False)
    return claim


def test_split_text_counts_the_inputs_that_separate_as_well():
    # a separates the four members, b is ordered as the verdicts too, c is not
    inputs = pd.DataFrame({"a": [1.0, 2, 3, 4], "b": [0.1, 0.2, 0.9, 1.0],
                           "c": [5.0, 1, 4, 2]})
    for n in "abc":
        inputs[f"unit_{n}"] = inputs[n] / inputs[n].max()
    text = consistent.split_text(inputs, ["a", "b", "c"],
                                 ["holds", "holds", "contradicted", "contradicted"])
    assert text.startswith("b <= 0.55: holds, above: contradicted (4/4 members)")
    assert text.endswith("; 2 of 3 inputs separate as well")
    assert consistent.split_text(inputs, ["a"], ["holds"] * 4) == ""


def test_a_split_is_a_seeds_failure_when_it_goes_with_the_failing_members():
    """Readings item 22's cause of a split: set aside the members with a seed failing a
    path of the statement's stage; one verdict left, several, or none."""
    cause = consistent.split_cause
    assert cause([set(), set(), {"payload"}], ["holds", "holds", "contradicted"]) == \
        "a seed's policy failure"
    assert cause([set(), set(), {"payload"}], ["holds", "contradicted", "holds"]) == \
        "the members' physics"
    assert cause([{"payload"}, {"nitinol"}], ["holds", "contradicted"]).startswith("undecided")


def test_extend_adds_the_verdict_over_members_and_the_ranges(tmp_path):
    from pipeline.results import rederive

    rows, claims = rederive.rederive(pd.read_csv(ROOT / "data/results/per_seed.csv"))
    same_rows, same_claims = consistent.extend(rows, claims, tmp_path)  # no members
    assert list(same_claims.columns) == list(claims.columns)
    claim = _members(tmp_path, 65.0)
    rows2, claims2 = consistent.extend(rows, claims, tmp_path)
    row = claims2[claims2["claim"] == claim].iloc[0]
    assert row["verdict"] == "contradicted" and row["verdict_consistent"] == "depends"
    assert row["consistent_split"].startswith("noise_mm <= 0.1: contradicted, above: holds")
    assert row["consistent_split"].endswith("; 1 of 1 inputs separate as well")
    assert row["consistent_tally"] == "1 holds, 0 inconclusive, 1 contradicted"
    assert row["consistent_cause"] == "the members' physics"  # no seed fails a path
    shown = tables.consistent_section(claims2)
    assert len(shown) == (claims2["counted"] == "claim").sum()
    assert shown.set_index("statement").loc[claim, "consistent twins"] == "depends"
    assert tables.consistent_section(same_claims) is None
    assert list(row[["verdict_m01", "verdict_m02"]]) == ["contradicted", "holds"]
    lines = tables.consistent_lines(claims2)
    assert any(line.startswith("- m02: ") and " hold, " in line for line in lines)
    assert tables.consistent_lines(same_claims) == []
    judged = claims2[claims2["verdict"].isin(consistent.VERDICTS) & (claims2["claim"] != claim)]
    assert (judged["verdict_consistent"] == judged["verdict"] + " on every member").all()
    np.testing.assert_allclose(rows2["consistent_low"], rows2["reproduced"], equal_nan=True)
    np.testing.assert_allclose(rows2["consistent_high"], rows2["reproduced"], equal_nan=True)
    # the headline over the members: the one that depends, the rest as on the twin
    assert tables.consistent_count_line(same_claims) is None
    line = tables.consistent_count_line(claims2)
    counted = claims2[claims2["counted"] == "claim"]
    n_depends = int((counted["verdict_consistent"] == "depends").sum())
    assert line.startswith("Over the consistent twins (2 of 2 members run): ")
    assert f"{n_depends} depend on the member" in line and f"(of {len(counted)})" in line
    holds = int((counted["verdict_consistent"] == "holds on every member").sum())
    assert line.split(": ", 1)[1].startswith(f"{holds} hold on every member")


def _args(cache, out, obs, *extra) -> list[str]:
    """The collecting run's overrides at the test sizes."""
    return ["stage=consistent", "profile=smoke", f"cache.dir={cache}", f"figures.out_dir={out}",
            f"consistent.observations={obs}", f"consistent.members_out={out}/members",
            f"consistent.member_conf={out}/member", f"consistent.points_out={out}/points.jsonl",
            "consistent.points_per_wave=3", *extra]


def _run(cache, out, obs, *extra, popen=False):
    cmd = [sys.executable, "-m", "pipeline", *_args(cache, out, obs, *extra)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    if popen:
        return subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=True)


@pytest.mark.slow  # make check: about a minute of design points (make test stays under 10)
def test_stage_end_to_end_resumes_after_a_kill_and_says_when_nothing_is_consistent(tmp_path):
    data = yaml.safe_load(OBS.read_text())
    data["observations"][0]["z_mm"] = 500.0  # no twin tracks at half a metre
    obs = tmp_path / "obs.yaml"
    obs.write_text(yaml.safe_dump(data))
    cache, out = tmp_path / "cache", tmp_path / "out"
    proc = _run(cache, out, obs, popen=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(list(cache.glob("consistent/*/manifest.json"))) < 1:
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = {p.parent.name: p.stat().st_mtime for p in cache.glob("consistent/*/manifest.json")}
    assert 1 <= len(done) < 4, "killed after its first point"
    log = _run(cache, out, obs).stdout
    for key, mtime in done.items():  # the points computed before the kill are reused
        assert (cache / "consistent" / key / "manifest.json").stat().st_mtime == mtime
        assert f"cached {key}" in log
    table = pd.read_csv(out / "consistent.csv")
    assert len(table) == 3 and (table["wave"] == 1).all() and not table["not_implausible"].any()
    assert table["I_payload_circle_kmoc"].min() > 3 and (table["member"].isna()).all()
    md = (out / "consistent.md").read_text()
    assert "No design point is consistent" in md and "payload_circle_kmoc: smallest I" in md
    assert (out / "fig_consistent.png").exists() and (out / "fig_consistent.pdf").exists()
    assert not list((out / "member").glob("*.yaml"))


@pytest.mark.slow
def test_make_consistent_at_test_sizes_runs_waves_members_and_writes_every_output(tmp_path):
    """`make consistent` at the smoke sizes: 2 waves of 3 points, 2 members (each point
    kept: the tolerances are wide, and keep_stop=1 runs the second wave)."""
    data = yaml.safe_load(OBS.read_text())
    for o in data["observations"]:
        o["sd_obs_frac"] = o["sd_disc_frac"] = 100.0
    obs = tmp_path / "obs.yaml"
    obs.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    common = [f"figures.out_dir={out}", f"consistent.observations={obs}",
              f"consistent.members_out={out}/members", f"consistent.points_out={out}/points.jsonl",
              f"consistent.member_conf={tmp_path}/member", f"hydra.searchpath=[file://{tmp_path}]",
              "consistent.points_per_wave=3", "consistent.keep_stop=1.0"]

    def make(cache: str) -> subprocess.CompletedProcess:
        extra = " ".join([f"cache.dir={tmp_path / cache}", *common])
        run = subprocess.run(["make", "consistent", "CONSISTENT_PROFILE=smoke",
                              f"EXTRA={extra}"], cwd=ROOT, capture_output=True, text=True)
        assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
        return run

    run = make("cache")
    assert "consistent: wave 2: 3 of its 3 points to run" in run.stderr
    table = pd.read_csv(out / "consistent.csv")
    assert sorted(table["wave"].unique()) == [1, 2] and table["not_implausible"].all()
    assert sorted(table["member"].dropna()) == ["m01", "m02"]
    assert {"I_max", "payload_circle_kmoc_sd_mm", "k_cable_N_per_mm"} <= set(table.columns)
    for m in ("m01", "m02"):
        assert (tmp_path / "member" / f"{m}.yaml").read_text().startswith("# @package _global_")
        assert len(pd.read_csv(out / "members" / f"{m}.csv"))
    from pipeline.results import rederive

    rows, claims = consistent.extend(*rederive.rederive(pd.read_csv(out / "members" / "m01.csv")),
                                     out / "members")
    assert claims["verdict_consistent"].str.len().gt(0).any()
    assert "Fraction of the prior volume left" in (out / "consistent.md").read_text()
    assert len((out / "points.jsonl").read_text().splitlines()) == 6
    # a fresh clone of the same code (an empty cache) reads the committed points and
    # members: nothing runs again, and the outputs are the same bytes
    first = {p.name: p.read_bytes() for p in (out / "consistent.csv", out / "points.jsonl",
                                              out / "members" / "m01.csv")}
    again = make("cache2")
    assert "wave 1: 0 of its 3 points to run (3 committed)" in again.stderr
    assert "wave 2: 0 of its 3 points to run (3 committed)" in again.stderr
    assert "0 to run" in again.stderr
    assert not (tmp_path / "cache2" / "sim_train").exists()
    for p in (out / "consistent.csv", out / "points.jsonl", out / "members" / "m01.csv"):
        assert p.read_bytes() == first[p.name], p.name


@pytest.mark.slow  # make check: a member's claim stages at test sizes
def test_collect_leaves_members_pending_and_reads_committed_ones(tmp_path):
    """``consistent.members_pending``: the collecting run writes the match with no member
    computed, and says which are pending."""
    data = yaml.safe_load(OBS.read_text())
    for o in data["observations"]:
        o["sd_obs_frac"] = o["sd_disc_frac"] = 100.0
    obs = tmp_path / "obs.yaml"
    obs.write_text(yaml.safe_dump(data))
    cache, out = tmp_path / "cache", tmp_path / "out"
    _run(cache, out, obs, "consistent.max_waves=1", "consistent.members=2",
         "consistent.members_pending=true")
    md = (out / "consistent.md").read_text()
    assert "**Pending:** the verdict of m01, m02 has not been run" in md
    assert not list((out / "members").glob("m[0-9]*.csv"))
    assert not (cache / "sim_train").exists()
    assert len((out / "points.jsonl").read_text().splitlines()) == 3
    # the points are keyed as the waves key them: a plain run of the same match finds all
    # of them in the committed store
    n_points = len(list(cache.glob("consistent/*/manifest.json")))
    same = [a for a in _args(cache, out, obs, "consistent.max_waves=1",
                                 "consistent.members=2") if not a.startswith("stage=")]
    wave = subprocess.run([sys.executable, "-m", "pipeline.results.consistent_match", "wave",
                           "1", *same], cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                          capture_output=True, text=True, check=True)
    assert wave.stdout.strip() == "" and "0 of its 3 points to run" in wave.stderr
    assert len(list(cache.glob("consistent/*/manifest.json"))) == n_points


def test_figure_draws_the_projections_from_the_table_alone(tmp_path):
    from madqn import history_match as hm
    from pipeline.figures import fig_consistent

    ins = [hm.Input("a", 0.0, 1.0), hm.Input("b", 0.3, 60.0, log=True), hm.Input("c", 0, 2)]
    rng = np.random.default_rng(0)
    table = pd.DataFrame({"a": rng.uniform(0, 1, 40), "b": np.exp(rng.uniform(np.log(0.3),
                                                                             np.log(60), 40)),
                          "c": rng.uniform(0, 2, 40)})
    table["I_max"] = 10 * np.abs(table["a"] - 0.5)
    table["not_implausible"] = table["I_max"] <= 3
    low, frac = fig_consistent.profile(table, ins[0])
    assert low[0] > 3 and low[3] < 1 and frac[0] == 0 and frac[3] == 1
    files = fig_consistent.make(table, ins, tmp_path)
    assert sorted(f.suffix for f in files) == [".pdf", ".png"] and all(f.exists() for f in files)
    assert fig_consistent.make(table.iloc[:0], ins, tmp_path) == []


def test_a_point_outside_the_waves_is_refused_by_name():
    with pytest.raises(ValueError, match="no design point 0 of wave 9"):
        cm.point_values(_cfg(), 9, 0)


@pytest.mark.slow  # make check: every member of both readings judged again (about 40 s)
def test_results_md_gives_each_family_and_reading():
    """results.md's lines per twin family (publish.match_lines): item 22's headline from
    its report, the verdicts over its members and over the union once they have run, and
    the dynamic family's state."""
    from pipeline.results import publish, rederive

    rows, claims = rederive.rederive(pd.read_csv(ROOT / "data/results/per_seed.csv"))
    lines = publish.match_lines(rows, claims)
    report = (ROOT / publish.EMULATED_REPORT).read_text()
    if "\n## Headline\n" in report:
        assert any(line.startswith("With emulators (readings item 22)") for line in lines)
    emulated = ROOT / publish.EMULATED_DIR / "members.csv"
    assert any(line.startswith("Over item 22's members") for line in lines) == emulated.exists()
    assert any(line.startswith("Over both readings' members") for line in lines) == (
        emulated.exists() or (ROOT / publish.MEMBERS_DIR / "members.csv").exists())
    dynamic = any((ROOT / publish.DYNAMIC_DIR).rglob("*.jsonl"))
    assert any(line.startswith("The dynamic family") for line in lines) != dynamic
