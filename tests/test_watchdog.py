"""A healthy client never trips the robot server's watchdog (default 250 ms).

The control loop warms compiled code up before the first home, tells the robot to hold
(``stop``) when a run ends, and the stages measure the longest silence while commanded.
"""

from __future__ import annotations

import json
import logging
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from madqn.agents import MADQN
from madqn.hardware import protocol as P
from madqn.hardware.client import RemotePlant
from madqn.hardware.driver import PlantRobot
from madqn.hardware.guard import STALL_S
from madqn.hardware.server import RobotServer
from madqn.plant import make_plant
from madqn.run import run_episodes

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.timeout(300)


def served_cc(watchdog_s: float) -> RobotServer:
    return RobotServer(PlantRobot(make_plant("cc")), port=0, watchdog_s=watchdog_s)


def test_hold_disarms_the_watchdog_and_the_next_move_resumes():
    with served_cc(0.1) as srv:
        remote = RemotePlant(port=srv.address[1])
        remote.reset(0)
        remote.step([0.1, 0.0])
        remote.hold()
        time.sleep(0.3)  # three watchdog periods of silence, but the robot was told to hold
        assert not any("watchdog" in why for _, why in srv.stop_events)
        obs = remote.step([0.1, 0.0])  # no RobotStopped: a stop is not a watchdog stop
        assert obs.q_mm[0] == pytest.approx(0.2)
        assert remote.timing.max_gap_s < 0.1  # the held pause is not a gap: nothing was armed
        remote.close()


def test_a_silent_commanded_client_without_the_guard_is_measured_and_stopped():
    with served_cc(0.1) as srv:
        remote = RemotePlant(port=srv.address[1], stall_s=None)
        remote.reset(0)
        time.sleep(0.2)
        with pytest.raises(Exception, match="watchdog"):
            remote.step([0.1, 0.0])
        assert remote.timing.max_gap_s >= 0.2 and "before move" in remote.timing.max_gap_where
        assert any("watchdog" in why for _, why in srv.stop_events)
        remote.close()


def test_the_guard_stops_a_silent_client_and_the_next_move_resumes(caplog, capfd):
    with served_cc(0.25) as srv:
        remote = RemotePlant(port=srv.address[1])
        remote.reset(0)
        remote.step([0.1, 0.0])
        with caplog.at_level(logging.WARNING, logger="madqn.hardware.client"):
            time.sleep(0.6)  # a learner that takes 600 ms: over twice the watchdog
            obs = remote.step([0.1, 0.0])  # resumes: no RobotStopped
        assert obs.q_mm[0] == pytest.approx(0.2)
        whys = [why for _, why in srv.stop_events]
        assert not any("watchdog" in why for why in whys)
        assert whys[0] == "scene change requested" and whys[1].startswith("stop from the guard")
        (stall,) = remote.timing.stalls
        assert STALL_S * 1000 <= stall["silence_ms"] < 250 and stall["robot_t_s"] == 0.05
        assert "silent" in caplog.text and "sent stop" in caplog.text
        assert "keeper: the control loop was silent" in capfd.readouterr().err  # at once
        # the stop ended the silence: the held 600 ms is no commanded gap
        assert remote.timing.max_gap_s < 0.25
        assert remote.timing.long_silences == []  # the stop came within 100 ms
        remote.close()


def test_a_server_without_guard_connections_falls_back_to_a_thread(caplog, monkeypatch):
    """A server that ignores the hello's role answers the guard busy: the client's own
    thread guards the link, and says so."""
    original = P.parse_request
    monkeypatch.setattr(P, "parse_request", lambda msg: original(
        {k: v for k, v in msg.items() if k != "role"}))
    with served_cc(0.25) as srv, caplog.at_level(logging.WARNING, "madqn.hardware.client"):
        remote = RemotePlant(port=srv.address[1])
        remote.reset(0)
        remote.step([0.1, 0.0])
        time.sleep(0.4)
        remote.step([0.1, 0.0])
        assert "a thread of this process guards the link" in caplog.text
        assert len(remote.timing.stalls) == 1
        assert not any("watchdog" in why for _, why in srv.stop_events)
        remote.close()


def test_the_guard_sends_nothing_while_the_loop_keeps_up():
    with served_cc(0.25) as srv:
        remote = RemotePlant(port=srv.address[1])
        remote.reset(0)
        for _ in range(50):
            remote.step([0.01, 0.0])
            time.sleep(0.01)
        remote.close()
        assert remote.timing.stalls == [] and len(remote.timing.periods_s) == 49
        assert "stop requested" not in [why for _, why in srv.stop_events]
        summary = remote.timing.summary()
        assert summary["moves"] == 49 and 10 <= summary["period_median_ms"] < 60


class _SlowMADQN(MADQN):
    """MADQN whose every decision takes at least 3 ms: a control loop slower than the
    guard's 1 ms on any host, however fast (sleep only lengthens under load)."""

    def act(self, *args, **kwargs):
        time.sleep(0.003)
        return super().act(*args, **kwargs)


def test_a_run_with_the_guard_gives_the_same_steps_as_without():
    """The guard's stops change no value: a run stalled by a slow loop is the same bits."""
    runs = []
    for stall_s in (None, 0.001):  # 1 ms: a stop before nearly every step
        with served_cc(0.25) as srv:
            remote = RemotePlant(port=srv.address[1], stall_s=stall_s)
            ctrl = _SlowMADQN(n_seeds=1, seed=3, learning_starts=20, batch_size=16)
            res = run_episodes([remote], ctrl, [10.0, -10.0], 2, max_steps=40)
            remote.close()
            runs.append(res.steps.to_numpy())
            if stall_s is not None:
                assert len(remote.timing.stalls) > 10
    np.testing.assert_array_equal(runs[0], runs[1])


def test_warm_up_changes_nothing_a_run_computes():
    """The scratch copy has its own generators: a warmed controller's run is identical."""
    runs = []
    for warm in (False, True):
        ctrl = MADQN(n_seeds=1, seed=3, learning_starts=20, batch_size=16)
        if warm:
            ctrl.warm_up()
        res = run_episodes([make_plant("cc")], ctrl, [10.0, -10.0], 2, max_steps=40)
        runs.append(res.steps.drop(columns=[]).to_numpy())
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.timeout(600)
def test_every_robot_stage_runs_at_the_default_watchdog(tmp_path):
    """``make record`` at smoke size: every stage that drives a robot, against the served
    twin and nitinol at the default 250 ms watchdog; any stop the server made on its own
    fails the recording, and each stage's longest commanded silence is under half of it."""
    cache = tmp_path / "cache"
    run = subprocess.run([sys.executable, "-m", "pipeline.engine.record_runs", "--out",
                          str(tmp_path / "rec"), "profile=smoke", f"cache.dir={cache}"],
                         cwd=ROOT, capture_output=True, text=True, timeout=580)
    assert run.returncode == 0, run.stderr[-3000:]
    gaps = {}
    for manifest in cache.glob("*/*/manifest.json"):
        meta = json.loads(manifest.read_text())["meta"]
        if "link_worst_gap_ms" in meta:
            gaps[manifest.parts[-3]] = meta["link_worst_gap_ms"]
    from pipeline.engine.registry import NYLON_STAGES

    assert set(gaps) == {*NYLON_STAGES, "nitinol"}, gaps
    assert max(gaps.values()) < 125.0, gaps
