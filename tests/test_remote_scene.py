"""Scene requests over the hardware link: a served twin set to a payload, foam or rod gives
the same steps as the local plant; bad requests and robots that cannot set scenes."""

from __future__ import annotations

import logging
import socket
from collections.abc import Iterator

import numpy as np
import pytest

from madqn.hardware import protocol as P
from madqn.hardware.client import RemoteError, RemotePlant
from madqn.hardware.driver import PlantRobot, Robot
from madqn.hardware.server import RobotServer
from madqn.plant import Observation, Plant, make_plant
from madqn.robot.scene import SCENES, Foam
from pipeline.engine.plants import make_plants

pytestmark = pytest.mark.timeout(30)
ROD = {"rod_force_N": 1.5, "rod_contacts_s": [[0.5, 1.0]], "rod_ramp_s": 0.2}


class FixedSceneRobot(PlantRobot):
    """A robot whose scene is set up by hand: it keeps the interface's default configure."""

    configure = Robot.configure


def serve(plant: str, robot_class: type[PlantRobot] = PlantRobot, **params) -> RobotServer:
    return RobotServer(robot_class(make_plant(plant, **params), plant_params=params),
                       host="127.0.0.1", port=0).start()


@pytest.fixture
def twin() -> Iterator[RobotServer]:
    srv = serve("twin")
    yield srv
    srv.close()


@pytest.fixture
def raw(twin) -> Iterator[socket.socket]:
    """A raw socket to the served twin, hello done."""
    with socket.create_connection(twin.address, timeout=2.0) as s:
        assert ask(s, P.hello_request())["type"] == "hello"
        yield s


def ask(sock: socket.socket, msg: dict) -> dict:
    sock.sendall(P.encode(msg))
    header = sock.recv(4, socket.MSG_WAITALL)
    n = P.frame_length(header)
    return P.decode_body(sock.recv(n, socket.MSG_WAITALL))


def run(plant: Plant, seed: int, n_steps: int = 40) -> list[Observation]:
    """Reset, then a fixed diagonal sweep: bend down into the payload's pull, and back."""
    out = [plant.reset(seed)]
    for k in range(n_steps):
        out.append(plant.step([0.15 * np.cos(0.2 * k), 0.2 * np.sin(0.1 * k + 0.5)]))
    plant.close()
    return out


def assert_same_runs(remote: list[Observation], local: list[Observation]) -> None:
    for r, o in zip(remote, local, strict=True):
        assert np.array_equal(r.tip_mm, o.tip_mm) and np.array_equal(r.q_mm, o.q_mm)
        assert (r.t_s, r.contact_N, r.payload_g, r.clamped) == (
            o.t_s, o.contact_N, o.payload_g, o.clamped)
        assert np.array_equal(r.backbone_mm, o.backbone_mm)


def test_served_twin_with_a_payload_steps_like_the_local_one(twin):
    port = twin.address[1]
    remote = run(RemotePlant(port=port, payload_g=30.0), seed=4)
    local = run(make_plant("twin", payload_g=30.0), seed=4)
    assert_same_runs(remote, local)
    assert {o.payload_g for o in remote} == {30.0}
    # the default scene is sent too, so the next run does not inherit the 30 g
    unloaded = run(RemotePlant(port=port), seed=4)
    assert_same_runs(unloaded, run(make_plant("twin"), seed=4))
    assert unloaded[-1].tip_mm[1] < remote[-1].tip_mm[1] - 0.5  # 30 g pulls the tip down (+y)


def test_served_rod_scene_reports_the_local_contact_force(twin):
    remote = run(RemotePlant(port=twin.address[1], scene="rod", scene_params=ROD), seed=2)
    local = run(make_plant("twin", scene="rod", **ROD), seed=2)
    assert_same_runs(remote, local)
    force = np.array([o.contact_N for o in remote])
    t = np.array([o.t_s for o in remote])
    assert np.all(force[(t < 0.5) | (t > 1.5)] == 0.0)
    # the position-held rod presses with the commanded force at the end of its ramp,
    # then the force follows the robot's motion while the rod holds its place
    assert force[np.isclose(t, 0.7)] == pytest.approx(1.5, rel=0.02)
    assert np.all(force[(t > 0.7) & (t <= 1.3)] > 0.0)


def test_served_foam_from_a_dict_and_make_plants_for_remote(twin, make_cfg):
    foam = "++scene.foam={amplitude_mm:4.0,wavelength_mm:18.0,origin_mm:[0.0,8.0,28.0]}"
    port = twin.address[1]
    remote_cfg = make_cfg("plant=remote", f"plant.port={port}", "seeds=1", foam)
    local_cfg = make_cfg("plant=twin", "seeds=1", foam)
    for kw in ({"scene": "foam"}, {"scene": "rod", **ROD}, {"payload_g": 10.0}):
        (remote,) = make_plants(remote_cfg, 1, **kw)
        assert isinstance(remote, RemotePlant)
        if kw.get("scene") == "foam":
            assert remote.scene_params["foam"] == {**vars(Foam()), "amplitude_mm": 4.0,
                                                   "wavelength_mm": 18.0,
                                                   "origin_mm": [0.0, 8.0, 28.0]}
        remote_run, local_run = run(remote, seed=1), run(make_plants(local_cfg, 1, **kw)[0], 1)
        assert_same_runs(remote_run, local_run)
        assert max(o.contact_N for o in remote_run) > 0 or kw.get("payload_g") == 10.0
    (nitinol,) = make_plants(remote_cfg, 1, model="nitinol", payload_g=10.0, scene="foam")
    assert (nitinol.payload_g, nitinol.scene, nitinol.scene_params) == (10.0, "free", {})


def test_scene_takes_effect_at_the_next_home_with_reset(raw):
    assert ask(raw, P.home_request(reset=True, seed=0))["payload_g"] == 0.0
    ack = ask(raw, P.scene_request(30.0, "free", {"payload_from_s": 0.1}))
    assert ack == {"type": "scene", "payload_g": 30.0, "scene": "free",
                   "params": {"payload_from_s": 0.1}}
    assert ask(raw, P.move_request([0.1, 0.1]))["payload_g"] == 0.0  # old scene until reset
    assert ask(raw, P.home_request(reset=False))["payload_g"] == 0.0
    assert ask(raw, P.home_request(reset=True, seed=0))["payload_g"] == 0.0  # t = 0 < 0.1 s
    assert ask(raw, P.move_request([0.1, 0.1]))["payload_g"] == 0.0
    assert ask(raw, P.move_request([0.1, 0.1]))["payload_g"] == 30.0  # t = 0.1 s


BAD = {
    "unknown_scene": ({"scene": "lava"}, "bad_request", "valid names: free, foam, rod"),
    "unknown_param": ({"params": {"rod_speed": 1.0}}, "bad_request", "valid: payload_from_s"),
    "unknown_foam_field": ({"scene": "foam", "params": {"foam": {"colour": "grey"}}},
                           "bad_request", "fields from amplitude_mm"),
    "foam_not_object": ({"scene": "foam", "params": {"foam": 3}}, "bad_request",
                        '"foam" must be an object'),
    "bad_contacts": ({"scene": "rod", "params": {"rod_contacts_s": [[1, 2, 3]]}},
                     "bad_request", 'scene parameter "rod_contacts_s" must be a list of'),
    "contacts_strings": ({"scene": "rod", "params": {"rod_contacts_s": [["a", 1]]}},
                         "bad_request", '"rod_contacts_s" must be a list of [start_s, dur'),
    "dirs_short": ({"scene": "rod", "params": {"rod_dirs": [[1, 0]]}}, "bad_request",
                   '"rod_dirs" must be a non-empty list of [x, y, z]'),
    "unknown_rod_mode": ({"scene": "rod", "params": {"rod_mode": "magnet"}}, "bad_request",
                         "unknown rod_mode 'magnet'"),
    "rod_k_string": ({"scene": "rod", "params": {"rod_k_N_per_mm": "stiff"}}, "bad_request",
                     '"rod_k_N_per_mm" must be a number'),
    "negative_force": ({"scene": "rod", "params": {"rod_force_N": -1}}, "bad_request",
                       "rod_force_N must be"),
    "negative_payload": ({"payload_g": -5}, "bad_request", ">= 0 g"),
    "payload_string": ({"payload_g": "30"}, "bad_field", "must be a number"),
    "params_list": ({"params": [1, 2]}, "bad_field", "must be dict"),
}


@pytest.mark.parametrize("fields, code, says", BAD.values(), ids=BAD.keys())
def test_bad_scene_request_is_refused_and_the_server_goes_on(twin, raw, fields, code, says):
    assert ask(raw, P.scene_request(30.0, "free"))["type"] == "scene"
    ask(raw, P.home_request(reset=False))  # the motors are live again
    n_stops = len(twin.stop_events)
    err = ask(raw, {"type": "scene", **fields})
    assert (err["type"], err["code"], err["fatal"]) == ("error", code, False)
    assert says in err["message"]
    # refused like any other bad request: before the motors are stopped
    assert not twin.motors_stopped and len(twin.stop_events) == n_stops
    # the refused request changed nothing: the earlier 30 g comes in at the reset
    assert ask(raw, P.home_request(reset=True, seed=0))["payload_g"] == 30.0
    assert ask(raw, P.move_request([0.2, 0.0]))["q_mm"] == [0.2, 0.0]


def test_scene_needs_hello(twin):
    with socket.create_connection(twin.address, timeout=2.0) as s:
        assert ask(s, P.scene_request(10.0))["code"] == "hello_required"


def test_remote_plant_raises_the_servers_bad_request(twin):
    plant = RemotePlant(port=twin.address[1], scene="rod", scene_params={"rod_speed": 1.0})
    with pytest.raises(RemoteError, match="unknown scene parameter.*rod_force_N") as err:
        plant.reset(0)
    assert err.value.code == "bad_request" and plant.connected
    plant.scene_params = dict(ROD)  # fix it and go on over the same connection
    assert plant.reset(0).payload_g == 0.0 and plant.step([0.1, 0.0]).q_mm.tolist() == [0.1, 0]
    plant.close()


def test_robot_without_configure_answers_unsupported():
    srv = serve("twin", FixedSceneRobot)
    port = srv.address[1]
    try:
        with socket.create_connection(srv.address, timeout=2.0) as s:
            ask(s, P.hello_request())
            err = ask(s, P.scene_request(0.0))
            assert (err["code"], err["fatal"]) == ("unsupported", False)
        plant = RemotePlant(port=port, payload_g=10.0)
        with pytest.raises(RemoteError, match=f"robot at 127.0.0.1:{port} cannot set scene "
                                              "'free' with payload 10 g") as exc:
            plant.reset(0)
        assert exc.value.code == "unsupported" and "set it up by hand" in str(exc.value)
        plant.close()
        assert run(RemotePlant(port=port), seed=3)[-1].payload_g == 0.0  # default: goes on
    finally:
        srv.close()


def test_scene_check_off_goes_on_in_the_robots_own_scene(caplog):
    srv = serve("twin", FixedSceneRobot, payload_g=10.0)
    try:
        with caplog.at_level(logging.WARNING, logger="madqn.hardware.client"):
            obs = run(RemotePlant(port=srv.address[1], scene="foam", scene_check=False), 0, 3)
        assert obs[-1].payload_g == 10.0 and obs[-1].contact_N == 0.0
        assert "cannot set scene 'foam'" in caplog.text
    finally:
        srv.close()


def test_scene_check_is_a_pipeline_key(make_cfg):
    """The error's advice works from the command line: plant.scene_check=false."""
    assert make_plants(make_cfg("plant=remote", "seeds=1"), 1)[0].scene_check is True
    cfg = make_cfg("plant=remote", "seeds=1", "plant.scene_check=false")
    assert make_plants(cfg, 1)[0].scene_check is False
    with pytest.raises(Exception, match="scene_check"):
        make_cfg("plant=remote", "plant.scene_check=maybe")


def test_nitinol_sets_a_payload_but_no_scene_and_cc_neither():
    nitinol, cc = serve("nitinol", noise_mm=0.0), serve("cc")
    try:
        remote = run(RemotePlant(port=nitinol.address[1], payload_g=30.0), seed=5, n_steps=10)
        local = run(make_plant("nitinol", noise_mm=0.0, payload_g=30.0), seed=5, n_steps=10)
        assert_same_runs(remote, local)
        for srv, kw, says in ((nitinol, {"scene": "foam"}, r"models scene\(s\) free;"),
                              (cc, {"payload_g": 10.0}, "free and no payload")):
            with pytest.raises(RemoteError, match=says):
                RemotePlant(port=srv.address[1], **kw).reset(0)
            assert run(RemotePlant(port=srv.address[1]), seed=0, n_steps=2)[0].t_s == 0.0
    finally:
        nitinol.close()
        cc.close()


def test_protocol_scene_names_are_the_twins():
    assert P.SCENE_NAMES == SCENES
    req = P.parse_request({"type": "scene"})
    assert (req.payload_g, req.scene, req.params) == (0.0, "free", {})
    with pytest.raises(ValueError, match="unknown scene 'lava'"):
        RemotePlant(scene="lava")
    with pytest.raises(TypeError, match="JSON-able"):
        RemotePlant(scene="foam", scene_params={"foam": object()})


def test_rod_mode_and_stiffness_reach_the_served_twin(twin):
    params = {**ROD, "rod_mode": "position", "rod_k_N_per_mm": 5.0}
    remote = run(RemotePlant(port=twin.address[1], scene="rod", scene_params=params), seed=2)
    local = run(make_plant("twin", scene="rod", **params), seed=2)
    assert_same_runs(remote, local)
    force = run(make_plant("twin", scene="rod", **{**ROD, "rod_mode": "force"}), seed=2)
    assert any(not np.array_equal(r.tip_mm, p.tip_mm)
               for r, p in zip(remote, force, strict=True))
