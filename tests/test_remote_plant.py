"""RemotePlant against a served plant: same steps as local, limits from hello, failures."""

from __future__ import annotations

import importlib.util
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from madqn.hardware.client import RemotePlant
from madqn.plant import Observation, Plant, make_plant
from madqn.robot import cc
from madqn.task import circle

pytestmark = pytest.mark.timeout(60)
PLANTS = ["cc", pytest.param("twin", marks=pytest.mark.skipif(
    importlib.util.find_spec("madqn.robot.twin") is None, reason="twin not available"))]


def serve(plant: str, *params: str) -> tuple[subprocess.Popen, int]:
    """Start ``python -m madqn.hardware.server`` on a free loopback port."""
    proc = subprocess.Popen([sys.executable, "-m", "madqn.hardware.server", "--plant", plant,
                             "--port", "0", "--log-level", "WARNING", *params],
                            stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline().strip()
    if not line.startswith("listening on "):
        proc.kill()
        raise RuntimeError(f"server did not start: {line!r}")
    return proc, int(line.rsplit(":", 1)[1])


@pytest.fixture
def served(request) -> Iterator[tuple[subprocess.Popen, int]]:
    proc, port = serve(request.param)
    yield proc, port
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGCONT)  # in case a test paused it
        proc.kill()
    proc.wait(5)


def wait_paused(pid: int, timeout_s: float = 5.0) -> None:
    """Block until the process is really stopped (signal delivery is asynchronous)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        with open(f"/proc/{pid}/stat") as f:
            if f.read().rsplit(")", 1)[1].split()[0] == "T":
                return
        time.sleep(0.002)
    raise TimeoutError(f"process {pid} did not stop")


def assert_same(remote: Observation, local: Observation) -> None:
    assert np.array_equal(remote.tip_mm, local.tip_mm)
    assert np.array_equal(remote.true_tip_mm, remote.tip_mm)  # a robot knows only the tracker
    assert np.array_equal(remote.q_mm, local.q_mm)
    assert remote.t_s == local.t_s
    assert (remote.contact_N, remote.payload_g) == (local.contact_N, local.payload_g)
    assert (remote.clamped, remote.refused) == (local.clamped, local.refused)
    if local.backbone_mm is None:
        assert remote.backbone_mm is None
    else:
        assert np.array_equal(remote.backbone_mm, local.backbone_mm)


def proportional(obs: Observation, target_mm: np.ndarray, plant: Plant) -> np.ndarray:
    """Scripted controller: a damped Jacobian step on the nominal CC model, 0.2 mm cap."""
    jac = cc.jacobian(obs.q_mm, cc.L_MM, plant.r_mm)
    dq = np.linalg.solve(jac, 0.3 * (target_mm - obs.tip_mm[:2]))
    return np.clip(dq, -0.2, 0.2)


@pytest.mark.parametrize("served", PLANTS, indirect=True)
def test_scripted_run_gives_the_same_steps_as_the_local_plant(served):
    proc, port = served
    name = proc.args[proc.args.index("--plant") + 1]
    local, remote = make_plant(name), RemotePlant(port=port)
    try:
        local_obs = local.reset(11)  # first: a slow first solve must not trip the watchdog
        assert_same(remote.reset(11), local_obs)
        assert remote.r_mm == local.r_mm and remote.q_limit_mm == local.q_limit_mm
        for target in circle(period_s=10.0):
            dq = proportional(local.last, target, local)
            assert_same(remote.step(dq), local.step(dq))
        assert_same(remote.step([np.nan, 0.1]), local.step([np.nan, 0.1]))  # refused
        assert local.last.refused
        assert_same(remote.home(), local.home())
        for _ in range(40):  # push diagonally into the 90-degree limit: clamped steps
            assert_same(remote.step([0.2, 0.2]), local.step([0.2, 0.2]))
        assert local.last.clamped
        assert_same(remote.reset(12), local.reset(12))  # a second episode, reseeded
        for k in range(20):
            dq = [0.1 * np.sin(k), 0.2 * np.cos(k)]
            assert_same(remote.step(dq), local.step(dq))
    finally:
        remote.close()


@pytest.mark.parametrize("served, controller", [("cc", "kmoc"), ("cc", "madqn"), pytest.param(
    "twin", "kmoc", marks=PLANTS[1].marks)], indirect=["served"])
def test_run_trajectory_gives_the_same_steps_as_the_local_plant(served, controller):
    from madqn.agents import make_controller
    from madqn.run import run_trajectory
    from madqn.shield import ShieldConfig

    proc, port = served
    name = proc.args[proc.args.index("--plant") + 1]
    path = circle(period_s=1.5)
    hyper = {"learning_starts": 40} if controller == "madqn" else {}  # the last steps learn
    results = []
    for plant in (make_plant(name), RemotePlant(port=port)):
        try:
            results.append(run_trajectory([plant], make_controller(controller, seed=5, **hyper),
                                          path, shield=ShieldConfig(), lead_in_steps=20,
                                          progress=False))
        finally:
            plant.close()
    local, remote = (r.steps.drop(columns=["true_tip_x_mm", "true_tip_y_mm"]) for r in results)
    assert (local["phase"] == "track").sum() == len(path)
    assert local.equals(remote)


def test_limits_come_from_the_servers_hello():
    proc, port = serve("cc", "r_mm=4.0", "length_mm=28.0")
    remote = RemotePlant(port=port)
    try:
        assert remote.r_mm == cc.R_MM  # unknown until the hello
        remote.reset(0)
        assert remote.r_mm == 4.0 and remote.q_limit_mm == pytest.approx(4.0 * np.pi / 2)
        assert remote.max_step_mm == 0.2
        with pytest.raises(ValueError, match="per axis"):
            remote.step([0.25, 0.0])
        assert remote.last.q_mm.tolist() == [0.0, 0.0] and remote.t_s == 0.0
        assert remote.step([0.2, 0.0]).tip_mm[2] == pytest.approx(cc.tip_mm([0.2, 0], 28, 4)[2])
    finally:
        remote.close()
        proc.kill()
        proc.wait(5)


def test_no_server_is_a_clear_connection_error():
    with socket.socket() as s:  # a port that was free a moment ago: nobody listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.monotonic()
    with pytest.raises(ConnectionError, match=f"127.0.0.1:{port}"):
        RemotePlant(port=port, connect_timeout_s=1.0).reset(0)
    assert time.monotonic() - t0 < 1.5


@pytest.mark.parametrize("served", ["cc"], indirect=True)
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGSTOP], ids=["killed", "hung"])
def test_server_killed_under_the_client_raises_within_the_timeout(served, sig):
    proc, port = served
    remote = RemotePlant(port=port, read_timeout_s=0.5)
    try:
        remote.reset(0)
        for _ in range(20):
            remote.step([0.1, 0.05])
        q_before = remote.last.q_mm.copy()
        os.kill(proc.pid, sig)
        if sig == signal.SIGKILL:
            proc.wait(5)
        else:
            wait_paused(proc.pid)
        t0 = time.monotonic()
        with pytest.raises(ConnectionError, match=f"127.0.0.1:{port}") as err:
            remote.step([0.1, 0.05])
        assert time.monotonic() - t0 < 0.5 + 0.5
        assert ("did not answer" in str(err.value)) == (sig == signal.SIGSTOP)
        assert not remote.connected and np.array_equal(remote.last.q_mm, q_before)
        with pytest.raises(ConnectionError, match="call reset"):  # no silent reconnect
            remote.step([0.1, 0.05])
    finally:
        remote.close()


@pytest.mark.parametrize("served", ["twin"], indirect=True)
def test_server_killed_mid_run_leaves_a_readable_log(served, tmp_path):
    """A recorded remote run whose server dies: a clear error, and the MCAP so far reads."""
    from madqn.agents import KMOC
    from madqn.record import McapRecorder, read_steps
    from madqn.run import run_trajectory

    proc, port = served
    remote = RemotePlant(port=port, read_timeout_s=0.5)
    log = tmp_path / "run.mcap"

    class KillAfter(McapRecorder):
        def on_step(self, row, obs=None):
            super().on_step(row, obs)
            if row["step"] == 40:
                os.kill(proc.pid, signal.SIGKILL)

    with pytest.raises(ConnectionError, match=f"127.0.0.1:{port}"):
        with KillAfter(log, {"stage": "trajectory"}, source="remote") as rec:
            run_trajectory([remote], KMOC(), circle(), recorder=rec, lead_in_steps=0)
    remote.close()
    steps = read_steps(log)
    assert 40 <= len(steps) <= 42 and steps["step"].iloc[-1] >= 40


def _pipeline_remote(tmp_path, port: int, *overrides: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pipeline", "stage=hw_train", "profile=smoke",
                           "seeds=1", "plant=remote", f"plant.port={port}",
                           "plant.connect_timeout_s=1", f"cache.dir={tmp_path}/cache",
                           f"hydra.run.dir={tmp_path}/out", *overrides],
                          cwd=Path(__file__).resolve().parents[1], capture_output=True,
                          text=True, timeout=120)


@pytest.mark.timeout(180)
def test_pipeline_says_what_to_check_when_no_server_answers(tmp_path):
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = _pipeline_remote(tmp_path, port)
    assert out.returncode == 3, out.stderr[-2000:]
    assert "Traceback" not in out.stderr
    assert f"error: the robot link to 127.0.0.1:{port}: cannot reach" in out.stderr
    assert f"madqn.hardware.server --plant twin --port {port}" in out.stderr


@pytest.mark.timeout(180)
def test_pipeline_names_the_token_when_the_server_refuses_it(tmp_path):
    proc, port = serve("twin", "--token", "right")
    try:
        out = _pipeline_remote(tmp_path, port, "plant.token=wrong")
    finally:
        proc.kill()
        proc.wait(5)
    assert out.returncode == 3, out.stderr[-2000:]
    assert "Traceback" not in out.stderr and "unauthorized" in out.stderr
    assert "plant.token must be the server's --token" in out.stderr
