"""Security of the hardware link over real loopback sockets: where the server may listen,
TLS with a self-signed pair made by ``make cert``, the token check and its rate limit, and
stops reported to the client. ``0.0.0.0`` stands in for a lab network address; clients
connect over 127.0.0.1 (and 127.0.0.2 as a second peer)."""

from __future__ import annotations

import logging
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from madqn.hardware import protocol as P
from madqn.hardware.client import RemoteError, RemotePlant, RobotStopped
from madqn.hardware.driver import PlantRobot
from madqn.hardware.security import (
    AuthGate,
    InsecureBind,
    check_exposure,
    normalise_fingerprint,
    server_context,
)
from madqn.hardware.server import RobotServer
from madqn.plant import make_plant
from tests.conftest import ROOT

pytestmark = pytest.mark.timeout(60)
TOKEN = "lab-s3cret"


def make_pair(folder: Path) -> tuple[str, str, str]:
    """``make cert`` into ``folder``: (certificate, key, SHA-256 fingerprint as printed)."""
    out = subprocess.run(["make", "-s", "-C", str(ROOT), "cert", f"CERT_DIR={folder}"],
                         capture_output=True, text=True, check=True).stdout
    assert (folder / "robot.key").stat().st_mode & 0o077 == 0  # the key is private
    return str(folder / "robot.crt"), str(folder / "robot.key"), out.strip().split("=", 1)[1]


@pytest.fixture(scope="module")
def pair(tmp_path_factory) -> tuple[str, str, str]:
    return make_pair(tmp_path_factory.mktemp("cert"))


@pytest.fixture(scope="module")
def other_pair(tmp_path_factory) -> tuple[str, str, str]:
    return make_pair(tmp_path_factory.mktemp("other"))


def cc_server(**kw) -> RobotServer:
    return RobotServer(PlantRobot(make_plant("cc")), port=kw.pop("port", 0), **kw).start()


def port(srv: RobotServer) -> int:
    return srv.address[1]


def raw_hello(srv: RobotServer, token: str | None, source: str = "127.0.0.1") -> dict | None:
    """One hello from ``source`` on a plain socket; the reply, then None if closed after."""
    with socket.create_connection(("127.0.0.1", port(srv)), timeout=5.0,
                                  source_address=(source, 0)) as s:
        s.sendall(P.encode(P.hello_request(token)))
        reply = P.decode_body(s.recv(P.frame_length(s.recv(4, socket.MSG_WAITALL)),
                                     socket.MSG_WAITALL))
        if reply["type"] == "error" and reply["fatal"]:
            assert s.recv(1) == b""  # and the server closed the connection
        return reply


def test_exposure_policy():
    for host in ("127.0.0.1", "localhost", "::1", "127.0.0.2"):
        assert check_exposure(host, None, False, False) is None
    with pytest.raises(InsecureBind, match="without a token: pass --token"):
        check_exposure("0.0.0.0", None, True, False)
    with pytest.raises(InsecureBind, match="clear text.*--tls-cert and --tls-key"):
        check_exposure("192.168.1.4", TOKEN, False, False)
    assert check_exposure("0.0.0.0", TOKEN, True, False) is None
    assert "any client" in check_exposure("0.0.0.0", None, False, True)
    assert "clear text" in check_exposure("robot-pc", TOKEN, False, True)


def test_server_refuses_to_listen_off_loopback_without_token(pair):
    with pytest.raises(InsecureBind, match="--token"):
        RobotServer(PlantRobot(make_plant("cc")), host="0.0.0.0", port=0)
    with pytest.raises(InsecureBind, match="clear text"):
        RobotServer(PlantRobot(make_plant("cc")), host="0.0.0.0", port=0, token=TOKEN)
    out = subprocess.run([sys.executable, "-m", "madqn.hardware.server", "--plant", "cc",
                          "--host", "0.0.0.0", "--port", "0"], capture_output=True, text=True,
                         timeout=30, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin"})
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and "--token" in out.stderr and "--insecure" in out.stderr


def test_insecure_is_logged_and_said_in_every_hello(caplog):
    with caplog.at_level(logging.WARNING):
        srv = cc_server(host="0.0.0.0", insecure=True)
    try:
        assert "INSECURE (--insecure) on 0.0.0.0: any client" in caplog.text
        for _ in range(2):
            sec = raw_hello(srv, None)["security"]
            assert sec["insecure"] and not sec["tls"] and "any client" in sec["warning"]
        with caplog.at_level(logging.WARNING, logger="madqn.hardware.client"):
            RemotePlant(port=port(srv)).connect()
        assert "runs with --insecure" in caplog.text
    finally:
        srv.close()


def test_tls_round_trip_with_token_off_loopback(pair):
    crt, key, fingerprint = pair
    srv = cc_server(host="0.0.0.0", token=TOKEN, tls=server_context(crt, key))
    try:
        for trust in ({"tls_ca": crt}, {"tls_fingerprint": fingerprint},
                      {"tls_ca": crt, "tls_fingerprint": normalise_fingerprint(fingerprint)}):
            plant = RemotePlant(port=port(srv), token=TOKEN, **trust)
            assert plant.reset(0).q_mm.tolist() == [0.0, 0.0]
            assert plant.step([0.1, -0.2]).q_mm.tolist() == [0.1, -0.2]
            assert plant.server_info["security"] == {"tls": True, "token": True,
                                                     "insecure": False}
            assert plant._sock.version() in ("TLSv1.2", "TLSv1.3")
            plant.close()
    finally:
        srv.close()


def test_untrusted_certificate_or_plain_peer_is_refused(pair, other_pair):
    crt, key, _ = pair
    srv = cc_server(tls=server_context(crt, key))
    plain = cc_server()
    try:
        with pytest.raises(ConnectionError, match="certificate that tls_ca .* does not trust"):
            RemotePlant(port=port(srv), tls_ca=other_pair[0]).reset(0)
        with pytest.raises(ConnectionError, match="tls_fingerprint does not trust.*is not the "
                                                  "pinned"):
            RemotePlant(port=port(srv), tls_fingerprint=other_pair[2]).reset(0)
        with pytest.raises(ConnectionError, match="does the server use TLS"):
            RemotePlant(port=port(srv), connect_timeout_s=1.0).reset(0)
        with pytest.raises(ConnectionError, match="TLS handshake .* failed"):
            RemotePlant(port=port(plain), tls_ca=crt).reset(0)
        with pytest.raises(ValueError, match="64 hex digits"):
            RemotePlant(tls_fingerprint="ab:cd")
        assert srv.controller is None and srv.motors_stopped
        plant = RemotePlant(port=port(srv), tls_ca=crt)  # and the server goes on
        assert plant.reset(0).t_s == 0.0
        plant.close()
    finally:
        srv.close()
        plain.close()


def test_wrong_token_is_rate_limited_per_peer(caplog):
    gate = AuthGate(TOKEN, burst=3, refill_s=1.5, fail_delay_s=0.05)
    srv = cc_server(token=TOKEN, auth=gate)
    try:
        with caplog.at_level(logging.WARNING, logger="madqn.hardware.server"):
            replies, times = [], []
            for token in (None, "wrong", "x" * 200):  # missing and wrong: the same answer
                t0 = time.monotonic()
                replies.append(raw_hello(srv, token))
                times.append(time.monotonic() - t0)
            assert all(r == replies[0] for r in replies)
            assert replies[0]["code"] == "unauthorized" and replies[0]["fatal"]
            assert min(times) >= 0.05
            limited = raw_hello(srv, TOKEN)  # the right token too, while the bucket is empty
            assert limited["code"] == "rate_limited" and "retry in" in limited["message"]
            assert raw_hello(srv, TOKEN, source="127.0.0.2")["type"] == "hello"  # another peer
        assert "127.0.0.1:" in caplog.text and "failed hello, missing or wrong token" in caplog.text
        assert "too many failed hellos from 127.0.0.1" in caplog.text
        time.sleep(1.6)  # one try comes back per refill_s; control is released meanwhile
        assert srv.controller is None
        assert raw_hello(srv, TOKEN)["type"] == "hello"
    finally:
        srv.close()


class FaultyRobot(PlantRobot):
    """A served cc whose driver fails on the 2nd move."""

    moves = 0

    def move(self, dq_mm):
        self.moves += 1
        if self.moves == 2:
            raise OSError("motor 2 encoder lost")
        return super().move(dq_mm)


def test_watchdog_stop_is_reported_and_remote_plant_raises():
    srv = RobotServer(PlantRobot(make_plant("cc")), port=0, watchdog_s=0.1).start()
    plant = RemotePlant(port=port(srv), stall_s=None)  # no guard: the watchdog's own stop
    try:
        plant.reset(0)
        plant.step([0.1, 0.0])
        time.sleep(0.3)
        with pytest.raises(RobotStopped, match="stopped the motors .* watchdog: nothing from "
                                               ".*call reset") as err:
            plant.step([0.1, 0.0])
        report = err.value.stopped
        assert report["kind"] == "watchdog" and report["robot_t_s"] == pytest.approx(0.05)
        assert 0.1 <= time.time() - report["at_unix_s"] < 5 and report["ago_s"] >= 0.1
        assert plant.q_mm.tolist() == [0.1, 0.0]  # nothing moved
        with pytest.raises(RobotStopped):  # and it stays refused until a home
            plant.step([0.1, 0.0])
        assert plant.home().q_mm.tolist() == [0.0, 0.0]
        assert plant.step([0.1, 0.0]).q_mm.tolist() == [0.1, 0.0]
    finally:
        plant.close()
        srv.close()


def test_fault_stop_is_reported_and_reset_goes_on():
    srv = RobotServer(FaultyRobot(make_plant("cc")), port=0).start()
    plant = RemotePlant(port=port(srv))
    try:
        plant.reset(0)
        plant.step([0.1, 0.0])
        with pytest.raises(RemoteError, match="robot_fault: OSError: motor 2") as err:
            plant.step([0.1, 0.0])
        assert err.value.stopped["kind"] == "fault" and srv.motors_stopped
        with pytest.raises(RobotStopped, match="robot fault on move"):
            plant.step([0.1, 0.0])
        assert plant.reset(1).q_mm.tolist() == [0.0, 0.0]
        assert plant.step([0.0, 0.2]).q_mm.tolist() == [0.0, 0.2]
    finally:
        plant.close()
        srv.close()


@pytest.mark.timeout(900)
def test_trajectory_stage_runs_against_a_twin_served_over_tls(pair, make_cfg, tmp_path):
    from madqn.record import read_metadata
    from pipeline.engine.runner import Resolver

    crt, key, fingerprint = pair
    # a slow shared machine must not trip the watchdog: this test is about the TLS link
    srv = RobotServer(PlantRobot(make_plant("twin")), port=0, token=TOKEN, watchdog_s=5.0,
                      tls=server_context(crt, key)).start()
    try:
        cfg = make_cfg("stage=trajectory", "profile=smoke", "seeds=1", "plant=remote",
                       f"plant.port={port(srv)}", f"plant.token={TOKEN}", f"plant.tls_ca={crt}",
                       f"plant.tls_fingerprint={fingerprint}", f"cache.dir={tmp_path}")
        entry = Resolver(cfg).ensure("trajectory")
        meta = read_metadata(entry.path / "run.mcap")
        assert meta["stage"] == "trajectory" and meta["source"] == "remote"
        assert srv._seq > 100  # every step went over the link
        # how long to wait for the robot is not what the result depends on; the robot's
        # identity from its hello is (tests/test_robot_identity.py)
        again = make_cfg("stage=trajectory", "profile=smoke", "seeds=1", "plant=remote",
                         f"plant.port={port(srv)}", f"plant.token={TOKEN}", f"plant.tls_ca={crt}",
                         f"plant.tls_fingerprint={fingerprint}", f"cache.dir={tmp_path}",
                         "plant.connect_timeout_s=3", "plant.read_timeout_s=2")
        assert Resolver(again).ensure("trajectory").key == entry.key
    finally:
        srv.close()
