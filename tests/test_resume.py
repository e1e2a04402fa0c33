"""Robot time is never thrown away: a run checkpoints at every finished episode and a
rerun goes on from the last one (madqn.checkpoint, madqn.record.FileCheckpoints)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

from madqn.agents import MADQN, SingleDQN
from madqn.checkpoint import capture, restore
from madqn.hardware.client import RemotePlant
from madqn.plant import make_plant
from madqn.record import FileCheckpoints, McapRecorder, read_steps
from madqn.run import train

ROOT = Path(__file__).resolve().parents[1]
TARGET = [8.0, -6.0]
pytestmark = pytest.mark.timeout(300)


class Interrupted(Exception):
    pass


class CutAfter(FileCheckpoints):
    """Checkpoints that stop the run right after saving its ``after``-th episode."""

    def __init__(self, path, after: int):
        super().__init__(path)
        self.after = after

    def save(self, state: dict) -> None:
        super().save(state)
        if state["episodes"] == self.after:
            raise Interrupted


def controller(kind: str):
    cls = MADQN if kind == "madqn" else SingleDQN
    return cls(n_seeds=1, seed=3, learning_starts=20, batch_size=16)


def episodes(res) -> pd.DataFrame:
    return res.episodes.drop(columns="wall_s")  # measured, not computed


@pytest.mark.parametrize("kind", ["madqn", "dqn"])
def test_a_local_twin_resumed_is_the_run_never_interrupted(kind, tmp_path):
    full = train(controller(kind), [make_plant("twin")], TARGET, 4, seeds=[3])
    ckpt = tmp_path / "run.pt"
    with pytest.raises(Interrupted):
        train(controller(kind), [make_plant("twin")], TARGET, 4, seeds=[3],
              checkpoints=CutAfter(ckpt, 2))
    assert torch.load(ckpt, weights_only=True)["episodes"] == 2
    with McapRecorder(tmp_path / "run.mcap", {"config": {}}, source="twin") as rec:
        resumed = train(controller(kind), [make_plant("twin")], TARGET, 4, seeds=[3],
                        checkpoints=FileCheckpoints(ckpt), recorder=rec)
    pd.testing.assert_frame_equal(resumed.steps, full.steps, check_exact=True)
    pd.testing.assert_frame_equal(episodes(resumed), episodes(full), check_exact=True)
    logged = read_steps(tmp_path / "run.mcap")  # the earlier episodes are in the log too
    assert len(logged) == len(full.steps)
    np.testing.assert_array_equal(logged["error_mm"], full.steps["error_mm"])


def test_a_finished_run_resumed_only_returns_its_rows(tmp_path):
    ckpt = FileCheckpoints(tmp_path / "run.pt")
    done = train(controller("madqn"), [make_plant("cc")], TARGET, 2, seeds=[3],
                 checkpoints=ckpt)
    again = train(controller("madqn"), [make_plant("cc")], TARGET, 2, seeds=[3],
                  checkpoints=ckpt)
    pd.testing.assert_frame_equal(again.steps, done.steps, check_exact=True)


def test_capture_and_restore_round_trip_every_kind_of_state():
    class Thing:
        def __init__(self):
            self.a = np.arange(4.0)
            self.view = self.a[1:]  # shares a's memory
            self.t = torch.zeros(3)
            self.rng = np.random.default_rng(1)
            self.trng = torch.Generator().manual_seed(2)
            self.scalar, self.f32 = 3, np.float32(0.5)
            self.items = [np.ones(2), {"k": torch.ones(1)}]

    src, dst = Thing(), Thing()
    src.a[:] = 7.0
    src.t += 2.0
    src.rng.random(5)
    torch.rand(3, generator=src.trng)
    src.scalar, src.f32 = 9, np.float32(1.5)
    src.items[0][:] = 4.0
    src.items[1]["k"] += 1.0
    restore(dst, torch.load(_saved(capture(src)), weights_only=True))
    assert dst.view.base is dst.a and dst.view.tolist() == [7.0, 7.0, 7.0]
    assert dst.t.tolist() == [2.0, 2.0, 2.0] and dst.scalar == 9
    assert dst.f32 == np.float32(1.5) and dst.f32.dtype == np.float32
    assert dst.rng.random() == src.rng.random()
    assert torch.rand(1, generator=dst.trng).item() == torch.rand(1, generator=src.trng).item()
    assert dst.items[0].tolist() == [4.0, 4.0] and dst.items[1]["k"].item() == 2.0


def _saved(tree):
    import io

    buf = io.BytesIO()
    torch.save(tree, buf)
    buf.seek(0)
    return buf


def serve_twin() -> tuple[subprocess.Popen, int]:
    proc = subprocess.Popen([sys.executable, "-m", "madqn.hardware.server", "--plant", "twin",
                             "--port", "0", "--log-level", "WARNING"], cwd=ROOT,
                            stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline().strip()
    assert line.startswith("listening on "), line
    return proc, int(line.rsplit(":", 1)[1])


class KillAfterEpisode:
    """A recorder that kills the robot server when episode ``episode`` has ended."""

    def __init__(self, proc: subprocess.Popen, episode: int):
        self.proc, self.episode = proc, episode

    def on_step(self, row, obs) -> None:
        pass

    def on_episode(self, row) -> None:
        if row["episode"] == self.episode:
            os.kill(self.proc.pid, signal.SIGKILL)
            self.proc.wait(5)


def test_a_served_twin_killed_mid_run_resumes_and_finishes(tmp_path):
    ckpt = FileCheckpoints(tmp_path / "run.pt")
    proc, port = serve_twin()
    try:
        with pytest.raises(ConnectionError, match="robot server"):
            train(controller("madqn"), [RemotePlant(port=port)], TARGET, 4, seeds=[3],
                  checkpoints=ckpt, recorder=KillAfterEpisode(proc, 2))
    finally:
        proc.kill()
        proc.wait(5)
    done = torch.load(ckpt.path, weights_only=True)["episodes"]
    assert done == 2  # episodes 0 and 1 were saved; episode 2's home found no robot
    proc, port = serve_twin()  # the robot is back (a new address even)
    try:
        remote = RemotePlant(port=port)
        res = train(controller("madqn"), [remote], TARGET, 4, seeds=[3], checkpoints=ckpt)
        remote.close()
    finally:
        proc.kill()
        proc.wait(5)
    assert res.episodes["episode"].tolist() == [0, 1, 2, 3]
    assert torch.load(ckpt.path, weights_only=True)["episodes"] == 4
