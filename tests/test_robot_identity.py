"""A remote stage's cache key holds the served robot's identity, read from its hello.

A result measured on one robot is never served for another; with no robot listening the
key cannot be formed, so the run fails with the link error and never returns a cached
result.
"""

from __future__ import annotations

import socket

import numpy as np
import pytest

from madqn.hardware import protocol as P
from madqn.hardware.client import RemotePlant
from madqn.hardware.driver import PlantRobot, Reading, Robot, file_sha256
from madqn.hardware.server import RobotServer
from madqn.plant import make_plant
from pipeline.engine import plants as common
from pipeline.engine.context import StageContext
from pipeline.engine.runner import Resolver

pytestmark = pytest.mark.timeout(60)


def served(serial: str | None = None, **params) -> RobotServer:
    plant = make_plant("cc", **params)
    return RobotServer(PlantRobot(plant, plant_params=params, serial=serial), port=0).start()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_hello_reply_carries_the_robots_identity():
    with served("lab-7") as srv:
        remote = RemotePlant(port=srv.address[1])
        remote.connect()
        ident = remote.identity
        remote.close()
    assert ident["identity"]["name"] == "cc" and ident["identity"]["serial"] == "lab-7"
    assert ident["identity"]["length_mm"] == 30.0
    assert len(ident["identity"]["calibration_sha256"]) == 64
    assert ident["limits"]["max_step_mm"] > 0


def test_a_served_plants_calibration_hash_follows_its_parameters():
    a = PlantRobot(make_plant("cc"))
    b = PlantRobot(make_plant("cc", length_mm=31.0), plant_params={"length_mm": 31.0})
    assert a.identity()["calibration_sha256"] != b.identity()["calibration_sha256"]
    assert b.identity()["length_mm"] == 31.0
    assert PlantRobot(make_plant("cc")).identity() == a.identity()


class _Lab(Robot):
    """A minimal lab robot: identity from class attributes and a calibration file."""

    name, serial, length_mm = "lab-arm", "SN-0042", 30.0

    def __init__(self, calibration_sha256: str):
        self.calibration_sha256 = calibration_sha256

    def limits(self):
        return {"q_limit_mm": 1.0, "max_step_mm": 0.1, "r_mm": 2.0, "dt_s": 0.05}

    def home(self, reset, seed):
        return Reading(0.0, np.zeros(3), np.zeros(2), np.zeros(4))

    move = read = home

    def stop(self):
        return None


def test_a_lab_robot_sets_its_identity_from_attributes_and_a_file(tmp_path):
    f = tmp_path / "calibration.yaml"
    f.write_text("offsets_mm: [0.1, -0.2]\n")
    robot = _Lab(file_sha256(f))
    assert robot.identity() == {"name": "lab-arm", "serial": "SN-0042", "length_mm": 30.0,
                                "calibration_sha256": file_sha256(f)}
    reply = P.hello_reply(robot.name, robot.limits(), 250.0, identity=robot.identity())
    assert P.decode(P.encode(reply))["identity"]["serial"] == "SN-0042"


def test_an_identity_that_cannot_go_over_the_wire_fails_at_construction():
    robot = _Lab(object())  # not JSON-able
    with pytest.raises(TypeError, match="identity"):
        RobotServer(robot, port=0)


def test_the_cache_key_of_a_remote_stage_holds_the_robot(make_cfg):
    common._ROBOTS.clear()
    keys = {}
    for serial in ("A", "B"):
        with served(serial) as srv:
            cfg = make_cfg("stage=trajectory", "plant=remote", "seeds=1",
                           f"plant.port={srv.address[1]}")
            keys[serial] = Resolver(cfg).key("trajectory")
            assert Resolver(cfg).key("trajectory") == keys[serial]  # the same robot: one key
    assert keys["A"] != keys["B"]
    # an upstream stage on the robot is keyed by it too
    common._ROBOTS.clear()
    with served("A") as srv:
        cfg = make_cfg("stage=trajectory", "plant=remote", "seeds=1",
                       f"plant.port={srv.address[1]}")
        resolver = Resolver(cfg)
        assert resolver.key("trajectory") == keys["A"]
        assert resolver.inputs["hw_train"][1]["served_robot"]["identity"]["serial"] == "A"


def test_no_robot_listening_is_a_connection_error_before_any_cache_lookup(make_cfg, tmp_path):
    common._ROBOTS.clear()
    cfg = make_cfg("stage=trajectory", "plant=remote", "seeds=1", f"plant.port={free_port()}",
                   "plant.connect_timeout_s=0.5", f"cache.dir={tmp_path}")
    with pytest.raises(ConnectionError, match="cannot reach the robot server"):
        Resolver(cfg).ensure("trajectory")


def test_the_in_process_twin_asks_no_robot(make_cfg):
    cfg = make_cfg("stage=trajectory")
    assert common.robot_key(cfg) == {}
    resolver = Resolver(cfg)
    resolver.key("trajectory")
    assert "served_robot" not in resolver.inputs["trajectory"][1]


def test_a_remote_stages_log_names_the_robot(make_cfg, tmp_path):
    from madqn.record import read_metadata

    common._ROBOTS.clear()
    with served("lab-7") as srv:
        cfg = make_cfg("stage=trajectory", "profile=smoke", "plant=remote", "seeds=1",
                       f"plant.port={srv.address[1]}", f"cache.dir={tmp_path}",
                       "trajectory.shapes=[circle]")
        ctx = StageContext("trajectory", cfg, tmp_path, {}, "k", {})
        ctx.recorder(condition="x")
        ctx.finish(None)
    meta = read_metadata(tmp_path / "run.mcap")
    assert meta["served_robot"]["identity"]["serial"] == "lab-7"


def test_why_on_a_robot_that_does_not_answer_is_the_two_line_error():
    import subprocess
    import sys
    from pathlib import Path

    port = free_port()
    out = subprocess.run([sys.executable, "-m", "pipeline", "why", "stage=trajectory",
                          "plant=remote", "seeds=1", f"plant.port={port}",
                          "plant.connect_timeout_s=0.5"], capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parents[1], timeout=120)
    assert out.returncode == 3 and "Traceback" not in out.stderr, out.stderr[-2000:]
    first, second = out.stderr.strip().splitlines()[-2:]
    assert first.startswith(f"error: the robot link: cannot reach the robot server at "
                            f"127.0.0.1:{port}")
    assert f"--port {port}" in second
