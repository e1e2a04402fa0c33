"""Calibration of the twin: the excitation, the separable estimators, refusals, and recovery
of twins drawn at random in their documented ranges, in-process and served over TCP."""

from __future__ import annotations

import shutil
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import yaml

from madqn.calibration import Excitation, FitError, calibrate, run_excitation, set_payload
from madqn.calibration import separable as sep
from madqn.calibration.fit import TRADED_OFF
from madqn.plant import make_plant
from madqn.robot.effects import ActuationDelay, Backlash

ROOT = Path(__file__).resolve().parent.parent
# documented ranges (docs/models.md, DESIGN 3.2)
RANGES = {"rod_d_mm": (0.8, 1.2), "backlash_mm": (0.05, 0.15), "noise_mm": (0.1, 0.15),
          "capstan_mu": (0.1, 0.2), "k_cable_N_per_mm": (5.0, 50.0), "pretension_N": (0.5, 2.0)}
# the bounds: rod diameter 8 %, backlash 0.02 mm, noise 25 %, delay exact
BOUNDS = {"rod_d_mm": lambda t: 0.08 * t, "backlash_mm": lambda t: 0.02,
          "noise_mm": lambda t: 0.25 * t, "delay_steps": lambda t: 0}
N_SIGMA = 3.0  # "within its stated uncertainty": 3 sigma


def random_twin(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    twin = {k: round(float(rng.uniform(*r)), 4) for k, r in RANGES.items()}
    twin["delay_steps"] = int(rng.integers(0, 3))
    return twin


def assert_recovered(params: dict, sd: dict, true: dict) -> None:
    """Every claimed parameter within N_SIGMA of the truth (and the issue's bounds); the
    traded-off ones are applied as effective values and not claimed (docs/calibration.md)."""
    for k, t in true.items():
        if k in TRADED_OFF:
            assert k in params
            continue
        assert k in params, f"{k} not identified"
        err = abs(params[k] - t)
        assert err <= N_SIGMA * sd[k] + 1e-12, f"{k}: {params[k]:.4g} +- {sd[k]:.2g}, true {t}"
        if k in BOUNDS:
            assert err <= BOUNDS[k](t), f"{k}: {params[k]:.4g}, true {t}: outside the bound"


def test_schedule_respects_the_link_limits():
    d = Excitation()
    for k in range(len(d.payloads_g)):
        q, phases, holds = d.schedule(k)
        assert np.max(np.abs(np.diff(q, axis=0, prepend=np.zeros((1, 2))))) <= d.max_step_mm + 1e-9
        assert np.max(np.hypot(q[:, 0], q[:, 1])) < make_plant("twin").q_limit_mm
        assert {"hold", "step", "check"} <= set(phases)
        assert ("sweep" in phases) == (k in d.sweep_segments)
        assert len(set(holds[holds >= 0])) >= 15
    assert 60 < d.robot_time_s() < 180  # "a few minutes of robot time" at most


def test_actuated_matches_the_twins_delay_and_backlash():
    q = np.cumsum(np.random.default_rng(0).uniform(-0.2, 0.2, (300, 2)), axis=0)
    for d, width in ((0, 0.0), (1, 0.1), (2, 0.15)):
        delay, play = ActuationDelay(d), Backlash(width)
        delay.reset(np.zeros(2))
        play.reset(np.zeros(2))
        want = np.array([play(delay(x)) for x in q])
        np.testing.assert_allclose(sep.actuated(q, d, width), want, atol=1e-12)


def test_set_payload_reaches_the_twin_scene_and_refuses_the_cc():
    twin = make_plant("twin")
    set_payload(twin, 30.0)
    assert twin.reset(seed=0).payload_g == 30.0
    with pytest.raises(ValueError, match="payload"):
        set_payload(make_plant("cc"), 10.0)


def short_log(**design):
    base = dict(payloads_g=(0.0,), hold_radii_mm=(0.0, 2.0), hold_dirs=3, check_steps=10,
                sweep_amp_mm=1.0)
    twin = dict(delay_steps=1, noise_mm=0.12)
    return run_excitation(lambda g: make_plant("twin", payload_g=g, **twin),
                          Excitation(**{**base, **design}))


@pytest.mark.parametrize("design, name", [
    ({"n_steps": 0}, "delay_steps"),
    ({"hold_steps": 3, "hold_radii_mm": (0.0,)}, "noise_mm"),
    ({"sweep_segments": ()}, "backlash_mm"),
    ({}, "rod_d_mm"),  # one payload: the stiffness cannot be told from the sag
])
def test_a_log_too_poor_is_refused_naming_the_parameter(design, name):
    with pytest.raises(ValueError, match=f"^{name}:"):
        calibrate(short_log(**design))


def test_a_noiseless_step_log_has_no_lag_to_refuse_silently():
    log = short_log()
    log[sep.TIP] = 0.0  # a tracker that never moves: no lag stands out
    with pytest.raises(ValueError, match="^delay_steps: no clear lag"):
        calibrate(log)


def test_in_process_random_twin_is_recovered():
    true = random_twin(11)
    cal = calibrate(run_excitation(lambda g: make_plant("twin", payload_g=g, **true)))
    assert_recovered(cal.params, cal.sd, true)
    # the held-back residual is the tracker noise: the fitted twin explains the rest
    assert cal.heldback_rms_mm < 1.2 * true["noise_mm"]
    assert len(cal.heldback) > 300


@contextmanager
def served_twin(params: dict):
    """The real robot server on a free loopback port, serving a twin with ``params``."""
    proc = subprocess.Popen([sys.executable, "-m", "madqn.hardware.server", "--plant", "twin",
                             "--port", "0", "--log-level", "WARNING",
                             *[f"{k}={v}" for k, v in params.items()]],
                            cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline().strip()
        assert line.startswith("listening on "), line
        yield int(line.rsplit(":", 1)[1])
    finally:
        proc.terminate()
        proc.wait(10)


def calibrate_served(true: dict, cache: Path) -> Path:
    """``stage=calibrate plant=remote`` against a served twin; the path it prints last."""
    with served_twin(true) as port:
        run = subprocess.run([sys.executable, "-m", "pipeline", "stage=calibrate",
                              "plant=remote", f"plant.port={port}", f"cache.dir={cache}"],
                             cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    last = run.stdout.strip().splitlines()[-1]
    assert last.startswith("calibration: "), run.stdout[-500:]
    return Path(last.split(": ", 1)[1])


@pytest.fixture(scope="module")
def served_calibration(tmp_path_factory):
    true = random_twin(3)
    path = calibrate_served(true, tmp_path_factory.mktemp("cache"))
    return true, path


@pytest.mark.timeout(600)
def test_served_twin_is_recovered_over_tcp(served_calibration):
    true, path = served_calibration
    out = yaml.safe_load(path.read_text())
    assert_recovered(out["params"], out["uncertainty"], true)
    assert out["plant"] == "remote" and out["heldback_rms_mm"] < 1.2 * true["noise_mm"]
    assert {p.name for p in path.parent.iterdir()} >= {"report.md", "heldback.png", "run.mcap"}
    assert "| rod_d_mm |" in (path.parent / "report.md").read_text()


def test_robot_calibration_builds_the_calibrated_twin(served_calibration, make_cfg):
    from pipeline.engine.plants import make_plants

    _, path = served_calibration
    params = yaml.safe_load(path.read_text())["params"]
    (plant,) = make_plants(make_cfg(f"robot.calibration={path}"), 1)
    assert plant.effects.backlash_mm == params["backlash_mm"]
    assert plant.effects.delay_steps == params["delay_steps"]
    from madqn.robot.chain import K_CABLE

    assert plant.chain.consts[K_CABLE] == params["k_cable_N_per_mm"]
    assert plant.k_joint_Nmm_per_rad == make_plant("twin", rod_d_mm=params["rod_d_mm"]
                                                   ).k_joint_Nmm_per_rad
    (quiet,) = make_plants(make_cfg(f"robot.calibration={path}", "effects=none"), 1)
    assert quiet.effects.backlash_mm == 0.0  # effects off stay off


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_recorded_source_refits_the_logged_experiment(served_calibration, make_cfg, tmp_path):
    from pipeline.engine.runner import Resolver

    _, path = served_calibration
    (tmp_path / "calibrate").mkdir()
    shutil.copy(path.parent / "run.mcap", tmp_path / "calibrate" / "run.mcap")
    cfg = make_cfg("stage=calibrate", "source=recorded", f"source.dir={tmp_path}",
                   f"cache.dir={tmp_path / 'cache'}")
    entry = Resolver(cfg).ensure("calibrate")
    again = yaml.safe_load((entry.path / "calibration.yaml").read_text())["params"]
    first = yaml.safe_load(path.read_text())["params"]
    assert again.keys() == first.keys()
    for k in first:
        assert again[k] == pytest.approx(first[k], rel=1e-9, abs=1e-12), k


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.parametrize("seed", [21, 22])
def test_more_served_random_twins(seed, tmp_path):
    true = random_twin(seed)
    out = yaml.safe_load(calibrate_served(true, tmp_path).read_text())
    assert_recovered(out["params"], out["uncertainty"], true)


def test_a_tip_that_does_not_sag_is_refused_naming_the_payload():
    """A robot that ignores the payload it is asked for: the fit would return a rod
    diameter out of nothing; it is refused, and the advice names the payload."""
    log = run_excitation(lambda g: make_plant("twin", delay_steps=1, noise_mm=0.12),
                         Excitation(payloads_g=(0.0, 30.0), hold_radii_mm=(0.0, 2.0),
                                    hold_dirs=3, check_steps=10, sweep_amp_mm=1.0))
    with pytest.raises(FitError, match="^rod_d_mm: the tip moves") as exc:
        calibrate(log)
    assert "does not sag under a payload" in exc.value.advice
    assert "payload.payloads_g" in exc.value.advice


@pytest.mark.parametrize("design", [{"n_steps": 0}, {"sweep_segments": ()}, {}])
def test_every_refusal_carries_advice(design):
    with pytest.raises(FitError) as exc:
        calibrate(short_log(**design))
    assert exc.value.advice and "\n" not in str(exc.value) + exc.value.advice


@pytest.mark.timeout(300)
def test_a_failed_fit_leaves_a_readable_log_and_refits_from_it(tmp_path):
    """The pipeline's two-line error (exit 4) names the cause and the kept log; the log
    has its summary (the standard reader opens it) and source=recorded refits it."""
    from mcap.reader import make_reader

    def pipeline(*overrides: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "pipeline", "stage=calibrate",
                               "payload.payloads_g=[0]", f"cache.dir={tmp_path}/cache",
                               f"hydra.run.dir={tmp_path}/out", *overrides], cwd=ROOT,
                              capture_output=True, text=True, timeout=240)

    out = pipeline()
    assert out.returncode == 4 and "Traceback" not in out.stderr, out.stderr[-2000:]
    lines = out.stderr.strip().splitlines()[-2:]
    assert lines[0].startswith("error: calibration: rod_d_mm: holds at payloads [0.0] g")
    assert lines[1].startswith("  set payload.payloads_g") and ".failed.mcap" in lines[1]
    kept = Path(lines[1].split("the run's log is ", 1)[1].split(":", 1)[0])
    with open(kept, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None
        n = sum(1 for _ in reader.iter_messages(topics=["/step"]))
    assert n > 1000
    recorded = tmp_path / "recorded" / "calibrate"
    recorded.mkdir(parents=True)
    shutil.copy(kept, recorded / "run.mcap")
    again = pipeline("source=recorded", f"source.dir={tmp_path}/recorded")
    assert again.returncode == 4, again.stderr[-2000:]
    assert "rod_d_mm: holds at payloads [0.0] g" in again.stderr
    assert ".failed.mcap" not in again.stderr  # a recording is not kept again
