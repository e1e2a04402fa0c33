"""The robustness map: points, their configs and stage keys, claim margins, the smoke map
end to end (a multirun of points, then the collecting run) and its table and figure."""

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.figures import fig_robustness
from pipeline.results import margins as claim_margins
from pipeline.results import robustness_map as rm
from pipeline.results.robustness_text import HEADING, flips, reading
from tests.conftest import ROOT

# two cheap assumptions: the foam's stiffness (foam only) and, added from the command
# line as any user may, the rod's ramp time (collision only, one value)
RAMP = ("+robustness.assumptions.rod_ramp_s={key: scene.rod.rod_ramp_s, default: 10.0, "
        "values: {low: 5.0}, unit: s, stages: [collision]}")
MAPPED = {"foam_k_N_per_mm": ("default", "low", "high"), "rod_ramp_s": ("default", "low")}


def _pipeline(*args, timeout=2400):
    return subprocess.run([sys.executable, "-m", "pipeline", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def test_points_apply_one_key_and_reach_only_their_stages(make_cfg):
    cfg = make_cfg()
    ids = [p.id for p in rm.points(cfg)]
    assert "foam_k_N_per_mm@low" in ids and "latency_ms@high" in ids
    foam = rm.point_by_id(cfg, "foam_k_N_per_mm@high")
    moved = rm.apply(cfg, foam)
    assert moved.scene.foam.k_N_per_mm == 0.3 and "k_N_per_mm" not in cfg.scene.foam
    rm.check_stages(cfg, foam)  # foam only
    shift = rm.apply(cfg, rm.point_by_id(cfg, "foam_y_shift_mm@low"))
    base = rm._base_vector(cfg, "scene.foam.origin_mm")
    assert list(shift.scene.foam.origin_mm) == [base[0], base[1] - 1.5, base[2]]
    noise = rm.point_by_id(cfg, "noise_mm@high")
    rm.check_stages(cfg, noise)  # hw_train and everything downstream, not sim_train
    wrong = rm.Point("noise_mm", "high", 0.2, noise.key, ("foam",))
    with pytest.raises(ValueError, match="changes the keys of"):
        rm.check_stages(cfg, wrong)
    with pytest.raises(ValueError, match="unknown robustness point"):
        rm.point_by_id(cfg, "noise_mm@middle")


def test_forthcoming_keys_and_default_values_are_skipped(make_cfg):
    cfg = make_cfg()
    missing = rm.Point("termination", "alt", "consecutive", "no_such_node.termination", ())
    assert "does not exist" in rm.skip_reason(cfg, missing)
    unknown = rm.Point("cable_travel_mm", "low", 4.5, "robot.params.no_such_parameter_mm", ())
    assert "takes no" in rm.skip_reason(cfg, unknown)
    same = rm.Point("noise_mm", "low", rm.default_value(cfg, "noise_mm"),
                    "effects.params.noise_mm", ())
    assert "is the default" in rm.skip_reason(cfg, same)
    run, skipped = rm.plan(make_cfg("robustness.include=[noise_mm,foam_k_N_per_mm]"))
    assert {p.assumption for p in run} == {"noise_mm", "foam_k_N_per_mm"} and not skipped
    with pytest.raises(ValueError, match="unknown assumptions"):
        rm.names(make_cfg("robustness.include=[no_such]"))


def test_margins_read_the_claims_per_seed_values_and_the_sign_check():
    from pipeline.results.claims import Claim

    def claim(counted="claim", name="c", **arms):
        return Claim(name, True, "", counted=counted,
                     per_seed={k: pd.Series(v) for k, v in arms.items()})

    assert claim_margins.margin(claim(margin=[0.1, 0.3]), pd.DataFrame()) == pytest.approx(0.2)
    band = claim(value=[60.0, 70.0], band_low=[52.0], band_high=[81.0])
    assert claim_margins.margin(band, pd.DataFrame()) == pytest.approx(65 - 52)
    assert claim_margins.margin(claim(deterministic=[0.78]), pd.DataFrame()) == 0.78
    assert np.isnan(claim_margins.margin(claim(), pd.DataFrame()))  # not checked
    rows = pd.DataFrame({"metric": ["rms", "rms", "max", "speed"],
                         "ratio": [1.5, 0.5 ** 0.5, 1.2, 9.0], "deviation": ["", "", "", ""]})
    factor = claim("summary", "every reproduced RMS and maximum within a factor of 2")
    assert claim_margins.margin(factor, rows) == pytest.approx(1 - 0.5849625, abs=1e-6)
    listed = rows.assign(deviation=["a reason", "", "", ""])
    assert claim_margins.margin(factor, listed) == pytest.approx(1 - 0.5849625, abs=1e-6)
    aside = factor._replace(claim=factor.claim + ", listed deviations aside")
    assert claim_margins.margin(aside, listed) == pytest.approx(0.5, abs=1e-6)
    claim_margins.check(pd.Series(["a", "b"]), pd.Series([True, False]),
                        pd.Series([0.1, float("nan")]))
    with pytest.raises(ValueError, match="disagree"):
        claim_margins.check(pd.Series(["a"]), pd.Series([True]), pd.Series([-0.1]))


def _table() -> pd.DataFrame:
    rows = []
    for level, value, holds in (("default", 0.05, True), ("low", 0.03, True),
                                ("high", 0.3, False)):
        rows.append({"claim": "c1", "assumption": "foam_k", "value": value, "holds": holds,
                     "margin": 0.1 if holds else -0.2, "level": level})
        rows.append({"claim": "c2", "assumption": "foam_k", "value": value, "holds": False,
                     "margin": -1.0, "level": level})
    return pd.DataFrame(rows, columns=rm.COLUMNS)


def test_reading_names_the_flips(tmp_path):
    table = _table()
    assert list(flips(table)["value"]) == [0.3]
    text = reading(table, {"travel_mm@low": "the twin plant takes no travel_mm"})
    assert text.startswith(HEADING)
    assert "c1: holds at default; foam_k = 0.3 (fails, margin -0.2)" in text
    assert "Fail at every value tried: c2" in text and "Not mapped: travel_mm@low" in text
    made = fig_robustness.make(table, tmp_path)
    assert sorted(p.name for p in made) == ["fig_robustness.pdf", "fig_robustness.png"]
    assert fig_robustness.make(table.iloc[0:0], tmp_path) == []


def test_the_default_column_is_compared_with_the_headline():
    from pipeline.results.robustness_text import AGAINST, against_headline

    headline = pd.DataFrame({"claim": ["c1", "c2", "c3"], "passed": [True, True, False],
                             "verdict": ["holds", "holds", "contradicted"]})
    text = against_headline(_table(), headline, "2 seeds")
    assert text.startswith(AGAINST) and "agrees with the headline's on 1" in text
    assert "- c2: headline holds (holds); map default fails (margin -1)" in text
    same = against_headline(_table(), headline.assign(passed=[True, False, False]), "2 seeds")
    assert "on 2." in same and "differ" not in same


@pytest.fixture(scope="module")
def smoke_map():
    """The smoke map of two assumptions: its points as a multirun, then the collection.

    Its own temporary directory, not pytest's: pytest prunes old base directories when
    another session starts, which on a shared machine can happen during this run."""
    with tempfile.TemporaryDirectory(prefix="robustness-map-") as name:
        yield _smoke_map(Path(name))


def _smoke_map(tmp: Path):
    common = ("profile=smoke", f"cache.dir={tmp}/cache", f"figures.out_dir={tmp}/figures",
              f"robustness.include=[{','.join(MAPPED)}]", RAMP)
    points = ",".join(["default", *(f"{a}@{lv}" for a, levels in MAPPED.items()
                                    for lv in levels if lv != "default")])
    sweep = _pipeline("-m", "stage=robustness", *common, "jobs=1", f"robustness.point={points}",
                      "hydra/launcher=basic", f"hydra.sweep.dir={tmp}/multirun")
    assert sweep.returncode == 0, sweep.stderr[-3000:]
    collect = _pipeline("stage=robustness", *common)
    assert collect.returncode == 0, collect.stderr[-3000:]
    return tmp, sweep.stdout + sweep.stderr, collect.stdout + collect.stderr


def test_smoke_map_table_figure_and_reading(smoke_map):
    tmp, _, collect_log = smoke_map
    assert "computing" not in collect_log.replace("[robustness] computing", "")  # all cached
    table = pd.read_csv(tmp / "figures" / "robustness.csv")
    assert list(table.columns)[:5] == ["claim", "assumption", "value", "holds", "margin"]
    claims = set(table["claim"])
    assert len(claims) > 10
    assert set(table["assumption"]) == set(MAPPED)
    for assumption, levels in MAPPED.items():
        assert set(table[table["assumption"] == assumption]["level"]) == set(levels)
        for level in levels:
            got = table[(table["assumption"] == assumption) & (table["level"] == level)]
            assert set(got["claim"]) == claims and len(got) == len(claims), (assumption, level)
    assert (table["holds"] == (table["margin"] > 0)).all()
    assert (tmp / "figures" / "fig_robustness.png").stat().st_size > 0
    assert (tmp / "figures" / "robustness.md").read_text().startswith(HEADING)


def test_points_share_the_stages_they_do_not_reach(smoke_map):
    tmp = smoke_map[0]
    # one default entry per stage; the foam points add two foam entries, the ramp point
    # one collision entry; every other stage is shared with the default point
    counts = {s: len([p for p in (tmp / "cache" / s).iterdir() if (p / "manifest.json").exists()])
              for s in rm.CLAIM_STAGES}
    assert counts == {**{s: 1 for s in rm.CLAIM_STAGES}, "foam": 3, "collision": 2}


def test_point_list_cli_has_usage_and_names_a_bad_override():
    run = [sys.executable, "-m", "pipeline.results.robustness_map"]
    ok = subprocess.run([*run, "--help"], capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0 and ok.stdout.startswith("usage:")
    bad = subprocess.run([*run, "profile=nosuch"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "profile/nosuch" in bad.stderr
    assert "Traceback" not in bad.stderr
