"""Robot server over real loopback sockets: messages, bad input, control, watchdog."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time

import numpy as np
import orjson
import pytest

from madqn.hardware import protocol as P
from madqn.hardware.client import RemoteError, RemotePlant
from madqn.hardware.server import PlantRobot, RobotServer, is_loopback
from madqn.plant import make_plant

pytestmark = pytest.mark.timeout(30)
TOKEN = "s3cret"


@pytest.fixture
def server():
    srv = RobotServer(PlantRobot(make_plant("cc")), port=0, watchdog_s=0.25).start()
    yield srv
    srv.close()


@pytest.fixture
def token_server():
    srv = RobotServer(PlantRobot(make_plant("cc")), port=0, token=TOKEN).start()
    yield srv
    srv.close()


@pytest.fixture
def raw(server):
    """Factory of raw sockets to the server; all closed at the end."""
    socks = []

    def connect() -> socket.socket:
        s = socket.create_connection(server.address, timeout=2.0)
        socks.append(s)
        return s

    yield connect
    for s in socks:
        s.close()


def recv(sock: socket.socket) -> dict | None:
    """One reply, or None when the server closed the connection."""
    header = _exact(sock, 4)
    if header is None:
        return None
    return P.decode_body(_exact(sock, P.frame_length(header)))


def _exact(sock: socket.socket, n: int) -> bytes | None:
    buf = b""
    while len(buf) < n:
        try:
            chunk = sock.recv(n - len(buf))
        except ConnectionResetError:
            return None
        if not chunk:
            return None
        buf += chunk
    return buf


def ask(sock: socket.socket, msg: dict) -> dict:
    sock.sendall(P.encode(msg))
    reply = recv(sock)
    assert reply is not None, f"server closed the connection after {msg}"
    return reply


def closed_by_server(sock: socket.socket) -> bool:
    return recv(sock) is None


def controlling(sock: socket.socket) -> None:
    assert ask(sock, P.hello_request())["type"] == "hello"
    assert ask(sock, P.home_request(reset=True, seed=0))["type"] == "read"


def wait_until(cond, timeout_s: float = 2.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.005)
    return cond()


def assert_serves_well_behaved_client(srv: RobotServer, token: str | None = None) -> None:
    assert wait_until(lambda: srv.controller is None), "control was not released"
    plant = RemotePlant(port=srv.address[1], token=token)
    try:
        assert plant.reset(0).q_mm.tolist() == [0.0, 0.0]
        assert plant.step([0.1, -0.2]).q_mm.tolist() == [0.1, -0.2]
    finally:
        plant.close()


def test_every_message_through_a_live_server(raw):
    s = raw()
    hello = ask(s, P.hello_request(client="test"))
    assert hello["version"] == P.PROTOCOL_VERSION and hello["robot"] == "cc"
    assert hello["limits"]["max_step_mm"] == 0.2
    assert hello["limits"]["q_limit_mm"] == pytest.approx(3.25 * np.pi / 2)
    home = ask(s, P.home_request(reset=True, seed=1))
    assert home["type"] == "read" and home["t_s"] == 0.0 and home["tip_mm"] == [0, 0, 30]
    moved = ask(s, P.move_request([0.2, -0.1]))
    assert moved["q_mm"] == [0.2, -0.1] and moved["motors_mm"] == [-0.1, 0.2, 0.1, -0.2]
    assert moved["seq"] == home["seq"] + 1 and moved["t_s"] == pytest.approx(0.05)
    assert len(moved["backbone_mm"]) == 17 and moved["contact_N"] == 0.0
    read = ask(s, {"type": "read"})
    assert read["q_mm"] == moved["q_mm"] and read["seq"] == moved["seq"] + 1
    stop = ask(s, {"type": "stop"})
    assert stop["type"] == "read" and stop["q_mm"] == moved["q_mm"]
    err = ask(s, {"type": "dance"})
    assert err["type"] == "error" and err["code"] == "unknown_type" and not err["fatal"]
    assert ask(s, P.home_request())["q_mm"] == [0.0, 0.0]


def test_commands_need_hello_then_home(raw):
    s = raw()
    assert ask(s, P.move_request([0.1, 0.1]))["code"] == "hello_required"
    assert ask(s, P.hello_request())["type"] == "hello"
    assert ask(s, {"type": "read"})["code"] == "not_homed"
    assert ask(s, P.move_request([0.1, 0.1]))["code"] == "not_homed"
    assert ask(s, P.home_request(reset=True))["type"] == "read"


FRAMING_ABUSE = {
    "random_bytes": np.random.default_rng(0).bytes(3000),
    "truncated_frame": (100).to_bytes(4, "big") + b'{"type": "rea',
    "length_4GiB": b"\xff\xff\xff\xff" + b"x" * 64,
    "zero_length": b"\x00\x00\x00\x00",
    "invalid_json": P.HEADER.pack(9) + b"{type:rd}",
    "non_object": P.HEADER.pack(6) + b"[1, 2]",
    "nan_literal": P.HEADER.pack(32) + b'{"type":"move","dq_mm":[NaN,0]}'.ljust(32),
    "infinity_literal": P.HEADER.pack(32) + b'{"type":"move","dq_mm":[1e999,0]}'.ljust(32),
}


@pytest.mark.parametrize("blob", FRAMING_ABUSE.values(), ids=FRAMING_ABUSE.keys())
@pytest.mark.parametrize("after_hello", [False, True])
def test_broken_framing_closes_only_that_connection(server, raw, blob, after_hello):
    bystander = raw()
    assert ask(bystander, {"type": "read"})["code"] == "hello_required"
    s = raw()
    if after_hello:
        controlling(s)
    s.sendall(blob)
    if blob.startswith((100).to_bytes(4, "big")):
        s.shutdown(socket.SHUT_WR)  # the frame is cut short by the client going away
    reply = recv(s)
    assert reply is None or (reply["type"] == "error" and reply["fatal"])
    assert closed_by_server(s)
    assert ask(bystander, {"type": "read"})["code"] == "hello_required"
    if after_hello:
        assert wait_until(lambda: server.motors_stopped)
    bystander.close()
    assert_serves_well_behaved_client(server)


BAD_MESSAGES = {
    "unknown_type": ({"type": "teleport", "to": [0, 0]}, "unknown_type"),
    "dq_string": ({"type": "move", "dq_mm": "0.1 0.1"}, "bad_field"),
    "dq_short": ({"type": "move", "dq_mm": [0.1]}, "bad_field"),
    "dq_bool": ({"type": "move", "dq_mm": [True, 0]}, "bad_field"),
    "dq_nan_as_null": ({"type": "move", "dq_mm": [float("nan"), 0.0]}, "bad_field"),
    "dq_missing": ({"type": "move"}, "bad_field"),
    "seed_float": ({"type": "home", "reset": True, "seed": 0.5}, "bad_field"),
    "step_over_0.2": (P.move_request([0.2000001, 0.0]), "step_limit"),
    "step_negative": (P.move_request([0.0, -0.25]), "step_limit"),
}


@pytest.mark.parametrize("msg, code", BAD_MESSAGES.values(), ids=BAD_MESSAGES.keys())
def test_bad_message_gets_error_and_no_motion(server, raw, msg, code):
    s = raw()
    controlling(s)
    before = ask(s, P.move_request([0.1, 0.1]))
    err = ask(s, msg)  # orjson writes NaN as null: the server sees a wrong type
    assert (err["type"], err["code"], err["fatal"]) == ("error", code, False)
    after = ask(s, {"type": "read"})
    assert after["q_mm"] == before["q_mm"] and after["t_s"] == before["t_s"]
    assert ask(s, P.move_request([0.1, 0.0]))["q_mm"] == pytest.approx([0.2, 0.1])
    s.close()
    assert_serves_well_behaved_client(server)


def test_move_beyond_the_cable_range_is_refused(server, raw):
    s = raw()
    controlling(s)
    limit = ask(s, P.hello_request())["limits"]["q_limit_mm"]
    reply = {}
    for _ in range(40):  # walk out along pitch until the next step would leave the disk
        reply = ask(s, P.move_request([0.2, 0.0]))
        if reply["type"] == "error":
            break
    assert reply["code"] == "range_limit"
    q = ask(s, {"type": "read"})["q_mm"]
    assert q[0] <= limit < q[0] + 0.2
    clamped = ask(s, P.move_request([0.2, 0.0], clamp=True))  # the client asks to clamp
    assert clamped["clamped"] and clamped["q_mm"][0] == pytest.approx(limit)
    s.close()
    assert_serves_well_behaved_client(server)


def test_version_mismatch_is_an_error_at_hello(server, raw):
    s = raw()
    err = ask(s, {"type": "hello", "version": 99})
    assert err["code"] == "version_mismatch" and err["fatal"] and closed_by_server(s)
    assert_serves_well_behaved_client(server)


@pytest.mark.parametrize("token", [None, "wrong", TOKEN + "x"])
def test_wrong_token_is_refused(token_server, token):
    with pytest.raises(RemoteError) as err:
        RemotePlant(port=token_server.address[1], token=token).reset(0)
    assert err.value.code == "unauthorized"
    assert_serves_well_behaved_client(token_server, token=TOKEN)


def test_second_controlling_client_is_refused(server):
    first = RemotePlant(port=server.address[1])
    try:
        first.reset(0)
        with pytest.raises(RemoteError) as err:
            RemotePlant(port=server.address[1]).reset(0)
        assert err.value.code == "busy" and "one controlling client" in str(err.value)
        first.home()  # the second client's retries outlast the watchdog of the first
        assert first.step([0.1, 0.1]).q_mm.tolist() == [0.1, 0.1]
    finally:
        first.close()
    assert_serves_well_behaved_client(server)


def test_watchdog_stops_a_silent_controller_and_the_session_goes_on(server, raw):
    s = raw()
    controlling(s)
    for _ in range(10):  # 20 Hz traffic must not trip the watchdog
        time.sleep(0.05)
        ask(s, P.move_request([0.1, 0.0]))
    t_last = time.monotonic()  # the reply came after the server took the request
    assert not server.motors_stopped and server.stop_events == []
    assert wait_until(lambda: server.motors_stopped, 1.0)
    t_stop, reason = server.stop_events[-1]
    assert "watchdog" in reason
    assert 0.25 - 0.01 <= t_stop - t_last < 0.25 + 0.1
    # the next replies say why and when; a move is refused until a home
    read = ask(s, {"type": "read"})
    assert read["q_mm"] == pytest.approx([1.0, 0.0]) and read["stopped"]["kind"] == "watchdog"
    assert "watchdog: nothing from" in read["stopped"]["reason"]
    assert read["stopped"]["ago_s"] >= 0 and read["stopped"]["robot_t_s"] == pytest.approx(0.5)
    refused = ask(s, P.move_request([0.1, 0.0]))
    assert (refused["code"], refused["fatal"]) == ("stopped", False) and refused["stopped"]
    home = ask(s, P.home_request())
    assert home["q_mm"] == [0.0, 0.0] and home["stopped"]["kind"] == "watchdog"
    moved = ask(s, P.move_request([0.1, 0.0]))
    assert moved["q_mm"] == [0.1, 0.0] and "stopped" not in moved


CLIENT = textwrap.dedent("""
    import sys, time
    from madqn.hardware.client import RemotePlant
    from madqn.task import circle
    plant = RemotePlant(port=int(sys.argv[1]))
    plant.reset(0)
    while True:
        for target in circle():
            tip = plant.last.tip_mm[:2]
            plant.step([max(-0.1, min(0.1, 0.05 * e)) for e in target - tip])
            time.sleep(0.05)
""")


# a frozen client's robot is held by its link keeper (a process of its own) before the
# watchdog would fire; the watchdog alone: tests/test_watchdog.py
@pytest.mark.parametrize("sig, why", [(signal.SIGKILL, "disconnected"),
                                      (signal.SIGSTOP, "stop from the guard")])
def test_client_killed_mid_trajectory_stops_the_motors(server, sig, why):
    proc = subprocess.Popen([sys.executable, "-c", CLIENT, str(server.address[1])])
    try:
        assert wait_until(lambda: server._seq >= 15, 15.0), "the client never got going"
        assert not server.motors_stopped
        t_kill = time.monotonic()
        os.kill(proc.pid, sig)
        assert wait_until(lambda: server.motors_stopped, 1.0)
        t_stop, reason = server.stop_events[-1]
        assert why in reason
        assert t_stop - t_kill < 0.3
    finally:
        proc.kill()
        proc.wait(5)
    assert_serves_well_behaved_client(server)


def test_cli_prints_address_first_and_serves(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "madqn.hardware.server", "--plant", "cc",
                             "--host", "127.0.0.1", "--port", "0", "--token", TOKEN,
                             "--set", "r_mm=4.0", "length_mm=28"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE,
                            text=True)
    try:
        line = proc.stdout.readline().strip()
        assert line.startswith("listening on 127.0.0.1:")
        plant = RemotePlant(port=int(line.rsplit(":", 1)[1]), token=TOKEN)
        plant.reset(3)
        assert plant.r_mm == 4.0 and plant.q_limit_mm == pytest.approx(4.0 * np.pi / 2)
        plant.close()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(5) == 0
        assert "controls cc" in proc.stderr.read()
    finally:
        proc.kill()
        proc.wait(5)


@pytest.mark.timeout(150)  # two server processes start (each may take 60 s on a loaded host)
def test_cli_serves_any_documented_parameter_and_refuses_unknown_names():
    from madqn.hardware.driver import parse_params, serve_plant

    assert parse_params(["a=0.9", "b=[1, 2]", "c=1e-3", "d=yes", "e={x: 1}", "f=word",
                         "g=null"]) == {"a": 0.9, "b": [1, 2], "c": 0.001, "d": True,
                                        "e": {"x": 1}, "f": "word", "g": None}
    robot = serve_plant("twin", parse_params(["rod_d_mm=0.9", "backlash_mm=0.12",
                                              "noise_mm=0.1", "delay_steps=1"]))
    assert robot.plant.effects.backlash_mm == 0.12 and robot.plant.effects.delay_steps == 1
    assert robot.plant_params["rod_d_mm"] == 0.9
    with pytest.raises(ValueError, match=r"unknown twin parameter\(s\) rod_dd_mm; valid: .*"
                                         "payload_g, .*rod_d_mm"):
        serve_plant("twin", {"rod_dd_mm": 0.9})
    with pytest.raises(ValueError, match="rod_d_mm must be a number, got 'thick'"):
        serve_plant("twin", {"rod_d_mm": "thick"})
    with pytest.raises(ValueError, match="is not NAME=VALUE"):
        parse_params(["rod_d_mm"])
    for argv, says in ((["--plant", "foo"], "invalid choice: 'foo' (choose from 'cc', "
                                            "'mujoco', 'nitinol', 'twin')"),
                       (["--plant", "cc", "--set", "r_mmm=4"], "unknown cc parameter(s) r_mmm; "
                                                              "valid: length_mm, r_mm")):
        out = subprocess.run([sys.executable, "-m", "madqn.hardware.server", "--port", "0",
                              *argv], capture_output=True, text=True, timeout=60)
        assert out.returncode == 2 and says in out.stderr and "remote" not in out.stderr
        assert "Traceback" not in out.stderr


def test_loopback_detection():
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.4")


def test_wire_bytes_are_json_objects(raw):
    s = raw()
    s.sendall(P.HEADER.pack(len(b'{"type":"hello","version":1}')) +
              b'{"type":"hello","version":1}')
    header = _exact(s, 4)
    body = _exact(s, int.from_bytes(header, "big"))
    assert orjson.loads(body)["type"] == "hello"
