"""The robot never faults because the learner is slow: training against the served twin
at the default 250 ms watchdog and the default threads, with a CPU hog on every core.

Over five runs: no watchdog stop (the run would end with RobotStopped, and the server
logs it), and every silence over 100 ms while the robot was commanded ends in a ``stop``
the client's guard sent and logged. The hogs are started here and stopped by their pids.
"""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from madqn.agents import MADQN
from madqn.hardware.client import RemotePlant
from madqn.run import train

ROOT = Path(__file__).resolve().parents[1]
RUNS = 5
pytestmark = [pytest.mark.timeout(900), pytest.mark.slow]


def start_hogs(n: int) -> list[int]:
    """``n`` busy processes (one per core); their pids."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]).pid for _ in range(n)]


def stop_hogs(pids: list[int]) -> None:
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        except (ProcessLookupError, ChildProcessError):
            pass


def test_training_under_a_hog_on_every_core_never_trips_the_watchdog(tmp_path, caplog):
    server_log = tmp_path / "server.log"
    with open(server_log, "w") as err:
        server = subprocess.Popen([sys.executable, "-m", "madqn.hardware.server", "--plant",
                                   "twin", "--port", "0"], cwd=ROOT, stdout=subprocess.PIPE,
                                  stderr=err, text=True)
    threads = torch.get_num_threads()
    hogs: list[int] = []
    summaries = []
    try:
        port = int(server.stdout.readline().strip().rsplit(":", 1)[1])
        torch.set_num_threads(os.cpu_count() or 1)  # the pipeline's default for one stage
        hogs = start_hogs(os.cpu_count() or 1)
        for run in range(RUNS):
            remote = RemotePlant(port=port)
            # learning from step 20 (the default waits 100): 180 learning steps a run
            ctrl = MADQN(n_seeds=1, seed=run, learning_starts=20)
            with caplog.at_level(logging.WARNING, logger="madqn.hardware.client"):
                caplog.clear()
                res = train(ctrl, [remote], [10.0, -8.0], 1, seeds=[run])  # raises on a stop
                remote.close()
            timing = remote.timing
            logged = caplog.text.count("sent stop")
            assert logged == len(timing.stalls), (logged, timing.stalls)
            long = [(round(1000 * s), kind) for s, kind in timing.long_silences]
            assert all(kind == "stop" for _, kind in long), long
            assert len(res.steps) > 150  # the episode ran its steps (no early arrival)
            summaries.append(timing.summary())
            print("under hogs:", summaries[-1], flush=True)  # for the record (pytest -s)
    finally:
        stop_hogs(hogs)
        torch.set_num_threads(threads)
        server.terminate()
        server.wait(10)
    assert "watchdog" not in server_log.read_text()
    worst = max(s["worst_gap_ms"] for s in summaries)
    assert worst < 250, summaries
