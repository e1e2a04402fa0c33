"""Values checked before computing: library checks, the env, and ``python -m pipeline``."""

import subprocess
import sys

import numpy as np
import pytest

from madqn.envs.continuum_tracking_v0 import TrackingCore
from madqn.validate import (
    InvalidValue,
    check_int,
    check_keys,
    check_number,
    check_path_mm,
    check_point_mm,
    check_target_mm,
    model_reach_mm,
    reach_mm,
)
from pipeline.engine.validate import validate
from tests.conftest import ROOT


def test_reach_is_the_cc_tip_at_the_bend_limit():
    assert reach_mm() == pytest.approx(60 / np.pi)  # 30 mm at 90 deg: L (1 - cos) / theta
    assert reach_mm(30.0, 45.0) < reach_mm()
    # the twin and the tube: bounded by the widest CC arc of their length (about 133 deg)
    assert model_reach_mm("cc") == pytest.approx(60 / np.pi)
    assert model_reach_mm("twin", {"length_mm": 15.0}) == pytest.approx(15.0 * 0.7246, rel=1e-3)
    assert model_reach_mm("nitinol") == pytest.approx(16 * 1.5 * 0.7246, rel=1e-3)


@pytest.mark.parametrize("value,rule", [([np.nan, 0], "finite"), ([np.inf, 0], "finite"),
                                        ([1, 2, 3], "2 elements"), ("ab", "pair"),
                                        ([100, 100], "beyond the robot's reach")])
def test_target_refusals_name_key_and_rule(value, rule):
    with pytest.raises(InvalidValue, match=rule) as err:
        check_target_mm("hw_train.target_mm", value, reach_mm())
    assert str(err.value).startswith("hw_train.target_mm") and "\n" not in str(err.value)
    assert err.value.key == "hw_train.target_mm"


def test_number_and_int_rules():
    assert check_number("k", 0.5, 0.0, 1.0, lo_open=True) == 0.5
    for bad, rule in ((0.0, "> 0"), (1.5, "<= 1"), (float("nan"), "finite"), (True, "number")):
        with pytest.raises(InvalidValue, match=rule):
            check_number("shield.beta", bad, 0.0, 1.0, lo_open=True)
    assert check_int("seeds", 3, 1) == 3
    with pytest.raises(InvalidValue, match="seeds: must be >= 1"):
        check_int("seeds", 0, 1)
    with pytest.raises(InvalidValue, match="integer"):
        check_int("seeds", 1.5, 1)
    with pytest.raises(InvalidValue, match="robot.params.lenght_mm"):
        check_keys("robot.params", ["lenght_mm"], ["length_mm"])


def test_path_rules():
    assert check_path_mm("p", [[1.0, 2.0]], reach_mm()).shape == (1, 2)
    with pytest.raises(InvalidValue, match="shape"):
        check_path_mm("p", [1.0, 2.0])
    with pytest.raises(InvalidValue, match="finite"):
        check_path_mm("p", [[np.nan, 2.0]])
    with pytest.raises(InvalidValue, match="reach"):
        check_path_mm("p", [[0.0, 0.0], [30.0, 0.0]], reach_mm())
    assert check_point_mm("p", (1, 2)).tolist() == [1.0, 2.0]


def test_env_refuses_unreachable_and_bad_targets():
    with pytest.raises(InvalidValue, match="target_mm.*reach"):
        TrackingCore(plant="cc", target_mm=(100.0, 100.0))
    with pytest.raises(InvalidValue, match="trajectory.*reach"):
        TrackingCore(plant="cc", trajectory="circle", trajectory_params={"radius_mm": 60.0})
    with pytest.raises(ValueError, match="payload_g: must be >= 0"):
        TrackingCore(plant="twin", payload_g=-1.0)
    TrackingCore(plant="cc", target_mm=(10.0, -10.0))  # the paper's target is fine


def test_default_and_smoke_configs_pass(make_cfg):
    for profile in ("paper", "smoke"):
        validate(make_cfg(f"profile={profile}"))
    validate(make_cfg("robot=nitinol", "stage=nitinol"))
    with pytest.raises(InvalidValue, match="foam.points_mm"):  # nylon-sized foam points
        validate(make_cfg("robot=nitinol"), stages=["foam"])


@pytest.mark.parametrize("overrides,key", [
    (["stage=hw_train", "hw_train.target_mm=[nan,0]"], "hw_train.target_mm"),
    (["stage=trajectory", "+shield.Kmm=1"], "shield.Kmm"),  # Hydra's hint, followed
    (["stage=trajectory", "shield.K_mm=abc"], "shield.K_mm"),  # a type error: 1 line, exit 2
    (["stage=hw_train", "hw_train.target_mm=[100,100]"], "hw_train.target_mm"),
    (["stage=trajectory", "trajectory.paths.circle.radius_mm=60"], "trajectory.paths.circle"),
    (["stage=payload", "payload.payloads_g=[0,-10]"], "payload.payloads_g[1]"),
    (["stage=trajectory", "shield.K_mm=-1"], "shield.K_mm"),
    (["stage=sim_train", "seeds=0"], "seeds"),
    (["stage=trajectory", "plant=remote"], "seeds"),  # one robot, three seeds
    (["stage=hw_train", "hw_train.target_mm=[1,2,3]"], "hw_train.target_mm"),
    (["stage=schema"], "stage"),
    (["plant=schema", "stage=sim_train"], "plant"),
    (["stage=all", "effects.params.backlash_mm=-0.1"], "effects.params.backlash_mm"),
])
def test_cli_refuses_bad_values_before_computing(tmp_path, overrides, key):
    out = subprocess.run([sys.executable, "-m", "pipeline", *overrides,
                          f"cache.dir={tmp_path}/cache"], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 2, out.stderr[-2000:]
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {key}"), out.stderr
    assert "Traceback" not in out.stderr and "computing" not in out.stdout
    assert not (tmp_path / "cache").exists()  # no cache entry, not even a directory
