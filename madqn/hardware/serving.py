"""Robot server of the hardware link: serves one :class:`Robot` over TCP (protocol v1).

Its command line, ``python -m madqn.hardware.server --plant twin --host 127.0.0.1 --port 0
[--token T] [--tls-cert C --tls-key K] [--set NAME=VALUE ...]`` (:mod:`.server`), serves a
simulated plant (a client may change its payload and scene with a ``scene`` request; the
``--set`` parameters stay); a lab serves its own hardware by writing a :class:`Robot` over
its motor driver and tracker and passing it to :class:`RobotServer`
(docs/hardware-protocol.md, "Writing a server for your robot"). Off loopback it needs a
token and TLS, or ``--insecure`` (:mod:`.security`).

Threads, stdlib only: one accept thread, one thread per connection. One client at a time
controls the robot (the first with a valid hello); the others are refused with ``busy``.
The controlling connection's thread also runs the watchdog: when the motors were
commanded and nothing arrives for ``watchdog_s``, the robot is stopped. A watchdog or fault
stop is reported in every reply (field ``stopped``) and refuses ``move`` until a ``home``.
"""

from __future__ import annotations

import logging
import socket
import ssl
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from madqn.hardware import protocol as P
from madqn.hardware.driver import Robot, beyond_limit, reading_message
from madqn.hardware.security import AuthGate, check_exposure

# silence after a motion command that stops the motors, s (docs/hardware-protocol.md 5)
WATCHDOG_S = 0.25
log = logging.getLogger("madqn.hardware.server")


class _Hangup(Exception):
    """Close this connection quietly (idle before hello, server shutting down)."""


@dataclass
class _Conn:
    sock: socket.socket
    peer: str
    opened_s: float
    controlling: bool = False
    guard: bool = False  # a hello with role "guard": may only send stop
    homed: bool = False  # each session starts with a home: the client cannot know q before
    last_msg_s: float = 0.0
    # a watchdog or fault stop not yet cleared by a home: reported in every reply
    stopped: dict[str, Any] | None = None


class RobotServer:
    """Serve ``robot`` on ``host:port`` (port 0: any free port; see :attr:`address`).

    Security: ``token`` is checked at hello through ``auth`` (default ``AuthGate(token)``:
    constant-time compare, per-peer rate limit); ``tls`` wraps every connection (e.g.
    :func:`madqn.hardware.security.server_context`). Off loopback both are required unless
    ``insecure``; else :class:`InsecureBind` is raised before anything is bound.

    State for logs and tests: :attr:`motors_stopped`, :attr:`stop_events` (list of
    ``(time.monotonic() s, reason)``), :attr:`controller` (peer or None).
    """

    def __init__(self, robot: Robot, host: str = "127.0.0.1", port: int = 0,
                 token: str | None = None, watchdog_s: float = WATCHDOG_S,
                 hello_timeout_s: float = 5.0, frame_timeout_s: float = 5.0,
                 max_connections: int = 8, tls: ssl.SSLContext | None = None,
                 insecure: bool = False, auth: AuthGate | None = None):
        self.robot = robot
        self.identity = dict(robot.identity())
        try:  # a robot whose identity cannot go over the wire fails here, not at a hello
            P.encode(P.hello_reply(robot.name, robot.limits(), 0.0, identity=self.identity))
        except TypeError as exc:
            raise TypeError(f"{type(robot).__name__}.identity() must be JSON-able: {exc}"
                            ) from None
        self.watchdog_s = float(watchdog_s)
        self.hello_timeout_s = float(hello_timeout_s)
        self.frame_timeout_s = float(frame_timeout_s)
        self.max_connections = int(max_connections)
        warning = check_exposure(host, token, tls is not None, insecure)
        if warning:
            log.warning("%s", warning)
        self.auth = auth if auth is not None or token is None else AuthGate(token)
        self.tls = tls
        self.security = {"tls": tls is not None, "token": self.auth is not None,
                         "insecure": bool(insecure)}
        if insecure:
            self.security["warning"] = warning or "server runs with --insecure"
        self._listener = socket.create_server((host, port))
        self.address: tuple[str, int] = self._listener.getsockname()[:2]
        self._lock = threading.Lock()  # guards controller and the connection count
        self._robot_lock = threading.Lock()
        self._closing = threading.Event()
        self._threads: list[threading.Thread] = []
        self._n_conns = 0
        self._seq = 0
        self._q_mm = np.zeros(2)
        self._t_s = 0.0  # robot clock of the last sample sent
        self.controller: str | None = None
        self.motors_stopped = True
        self.stop_events: list[tuple[float, str]] = []

    # -- lifecycle -----------------------------------------------------------------------
    def start(self) -> RobotServer:
        """Accept clients on a background thread; returns self."""
        t = threading.Thread(target=self._accept_loop, name="robot-accept", daemon=True)
        t.start()
        self._threads.append(t)
        return self

    def close(self) -> None:
        """Stop accepting, close every connection (stopping the robot), join the threads."""
        self._closing.set()
        self._listener.close()
        for t in list(self._threads):
            t.join(timeout=2.0)

    def __enter__(self) -> RobotServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def _accept_loop(self) -> None:
        self._listener.settimeout(0.2)  # wake up to notice close()
        while not self._closing.is_set():
            try:
                sock, addr = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            peer = f"{addr[0]}:{addr[1]}"
            with self._lock:
                full = self._n_conns >= self.max_connections
                self._n_conns += 0 if full else 1
            if full:
                log.warning("refusing %s: %d connections open", peer, self.max_connections)
                if self.tls is None:  # over TLS a plain frame would only garble the handshake
                    self._send_quiet(sock, P.error_reply("busy", "too many open connections"))
                sock.close()
                continue
            t = threading.Thread(target=self._serve, args=(sock, peer), daemon=True,
                                 name=f"robot-conn-{peer}")
            self._threads = [x for x in self._threads if x.is_alive()] + [t]
            t.start()

    # -- one connection ------------------------------------------------------------------
    def _serve(self, sock: socket.socket, peer: str) -> None:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn = _Conn(sock, peer, time.monotonic())
        log.info("%s connected", peer)
        try:
            if self.tls is not None:
                sock.settimeout(self.hello_timeout_s)
                try:
                    sock = conn.sock = self.tls.wrap_socket(sock, server_side=True)
                except (ssl.SSLError, OSError) as exc:
                    log.warning("%s: TLS handshake failed (%s); closing", peer, exc)
                    return
            while True:
                msg = self._recv(conn)
                if msg is None:
                    log.info("%s closed the connection", peer)
                    break
                conn.last_msg_s = time.monotonic()
                before = conn.stopped  # a home clears it: its reply says so too
                reply = self._handle(conn, msg)
                stopped = conn.stopped or before  # or this request's fault
                if stopped is not None:
                    reply["stopped"] = {**stopped,
                                        "ago_s": round(time.time() - stopped["at_unix_s"], 6)}
                sock.sendall(P.encode(reply))
                if reply["type"] == "error" and reply["fatal"]:
                    break
        except P.FrameError as exc:
            log.warning("%s: %s; closing", peer, exc)
            self._send_quiet(sock, P.error_reply(exc.code, str(exc)))
        except _Hangup as exc:
            log.info("%s: %s; closing", peer, exc)
        except OSError as exc:
            log.info("%s: connection lost (%s)", peer, exc)
        finally:
            if conn.controlling:
                self._stop(f"controlling client {peer} disconnected")
                with self._lock:
                    self.controller = None
            with self._lock:
                self._n_conns -= 1
            sock.close()

    def _recv(self, conn: _Conn) -> dict | None:
        header = self._recv_exact(conn, P.HEADER.size, in_frame=False)
        if header is None:
            return None
        body = self._recv_exact(conn, P.frame_length(header), in_frame=True)
        return P.decode_body(body)

    def _recv_exact(self, conn: _Conn, n: int, in_frame: bool) -> bytes | None:
        """Read n bytes, running the watchdog and the hello/frame deadlines meanwhile."""
        buf = bytearray()
        frame_deadline = time.monotonic() + self.frame_timeout_s
        while len(buf) < n:
            now = time.monotonic()
            waits = [0.5]  # poll for server shutdown
            if conn.controlling and not self.motors_stopped:
                waits.append(conn.last_msg_s + self.watchdog_s - now)
            if not conn.controlling and not conn.guard:
                waits.append(conn.opened_s + self.hello_timeout_s - now)
            if in_frame or buf:
                waits.append(frame_deadline - now)
            conn.sock.settimeout(max(min(waits), 0.001))
            try:
                chunk = conn.sock.recv(n - len(buf))
            except TimeoutError:
                self._on_timeout(conn, frame_deadline if (in_frame or buf) else None)
                continue
            if not chunk:
                if in_frame or buf:
                    raise P.FrameError("bad_frame", "connection closed inside a frame")
                return None
            buf += chunk
        return bytes(buf)

    def _on_timeout(self, conn: _Conn, frame_deadline: float | None) -> None:
        now = time.monotonic()
        if self._closing.is_set():
            raise _Hangup("server shutting down")
        if conn.controlling and not self.motors_stopped and \
                now - conn.last_msg_s >= self.watchdog_s:
            self._stop(f"watchdog: nothing from {conn.peer} for "
                       f"{1000 * (now - conn.last_msg_s):.0f} ms", conn, "watchdog")
        if not (conn.controlling or conn.guard) and \
                now - conn.opened_s >= self.hello_timeout_s:
            raise _Hangup(f"no hello within {self.hello_timeout_s:g} s")
        if frame_deadline is not None and now >= frame_deadline:
            raise P.FrameError("bad_frame", f"frame incomplete after {self.frame_timeout_s:g} s")

    # -- requests ------------------------------------------------------------------------
    def _handle(self, conn: _Conn, msg: dict) -> dict:
        try:
            req = P.parse_request(msg)
            if req.type == "hello":
                return self._hello(conn, req)
            if conn.guard:
                if req.type != "stop":
                    raise P.MessageError("guard_only", f'a guard connection may only send "stop",'
                                         f' not "{req.type}"')
                self._stop(f"stop from the guard of {self.controller}: its control loop was "
                           "silent")
                return P.stop_reply()
            if not conn.controlling:
                raise P.MessageError("hello_required", f'send "hello" before "{req.type}"')
            if req.type in ("move", "read") and not conn.homed:
                raise P.MessageError("not_homed", f'send "home" before the first "{req.type}"')
            return self._command(conn, req)
        except P.MessageError as exc:
            log.info("%s: %s: %s", conn.peer, exc.code, exc)
            return P.error_reply(exc.code, str(exc))

    def _hello(self, conn: _Conn, req: P.Request) -> dict:
        if req.version != P.PROTOCOL_VERSION:
            raise P.MessageError("version_mismatch", f"client speaks protocol {req.version}, "
                                 f"server speaks {P.PROTOCOL_VERSION}")
        if self.auth is not None and not conn.controlling:
            ip = conn.peer.rsplit(":", 1)[0]
            verdict, n = self.auth.admit(ip, req.token)
            if verdict == "limited":
                log.warning("%s: hello refused, too many failed hellos from %s (retry in "
                            "%.1f s)", conn.peer, ip, n)
                raise P.MessageError("rate_limited", f"too many failed hellos from {ip}; "
                                     f"retry in {n:.1f} s")
            if verdict == "wrong":
                log.warning("%s: failed hello, missing or wrong token (%d more tries from %s "
                            "before it is rate-limited)", conn.peer, int(n), ip)
                raise P.MessageError("unauthorized", "missing or wrong token")
        if req.role == "guard" and not conn.controlling:
            conn.guard = True
            log.info("%s guards %s for %s", conn.peer, self.robot.name, self.controller)
            return P.hello_reply(self.robot.name, self.robot.limits(), 1000 * self.watchdog_s,
                                 self.security, self.identity)
        with self._lock:
            if self.controller is not None and not conn.controlling:
                raise P.MessageError("busy", f"robot is controlled by {self.controller}; "
                                     "one controlling client at a time")
            self.controller = conn.peer
        conn.controlling = True
        log.info("%s controls %s (client %r)", conn.peer, self.robot.name, req.client)
        return P.hello_reply(self.robot.name, self.robot.limits(), 1000 * self.watchdog_s,
                             self.security, self.identity)

    def _command(self, conn: _Conn, req: P.Request) -> dict:
        with self._robot_lock:
            try:
                if req.type == "scene":
                    self.robot.check_scene(req.payload_g, req.scene, req.params)
                    # someone may be about to handle the robot: hold still until the next home
                    self._stop_locked("scene change requested")
                    self.robot.configure(req.payload_g, req.scene, req.params)
                    log.info("%s: scene %r, payload %g g, params %s from the next reset",
                             conn.peer, req.scene, req.payload_g, req.params)
                    return P.scene_reply(req.payload_g, req.scene, req.params)
                if req.type == "move":
                    if conn.stopped is not None:
                        raise P.MessageError("stopped", f"motors stopped ({conn.stopped['reason']})"
                                             '; send "home" before the next "move"')
                    self._check_move(np.array(req.dq_mm), req.clamp)
                    reading = self.robot.move(np.array(req.dq_mm))
                    self.motors_stopped = False
                elif req.type == "home":
                    reading = self.robot.home(req.reset, req.seed)
                    self.motors_stopped = False
                    conn.homed = True
                    conn.stopped = None
                elif req.type == "stop":
                    self._stop_locked("stop requested")
                    if not conn.homed:
                        raise P.MessageError("not_homed", "motors stopped; no reading is "
                                             'available before the first "home"')
                    reading = self.robot.read()
                else:
                    reading = self.robot.read()
            except P.MessageError:
                raise
            except Exception as exc:  # a driver fault must not take the server down
                log.exception("robot fault on %s", req.type)
                self._stop_locked(f"robot fault on {req.type}: {type(exc).__name__}: {exc}",
                                  conn, "fault")
                return P.error_reply("robot_fault", f"{type(exc).__name__}: {exc}")
            self._q_mm = np.asarray(reading.q_mm, dtype=float)
            self._t_s = float(reading.t_s)
            self._seq += 1
            return reading_message(reading, self._seq)

    def _check_move(self, dq_mm: np.ndarray, clamp: bool) -> None:
        lim = self.robot.limits()
        if np.any(np.abs(dq_mm) > lim["max_step_mm"] + P.ROUNDOFF_MM):
            raise P.MessageError("step_limit", f"increment {dq_mm.tolist()} mm exceeds "
                                 f"{lim['max_step_mm']} mm per axis per step")
        q_new = self._q_mm + dq_mm
        per_motor = bool(lim.get("per_motor", False))
        if not clamp and beyond_limit(q_new, lim["q_limit_mm"] + P.ROUNDOFF_MM, per_motor):
            region = "each motor's travel" if per_motor else "the cable disk of radius"
            raise P.MessageError("range_limit", f"move to q = {q_new.tolist()} mm leaves "
                                 f"{region} {lim['q_limit_mm']:.4f} mm")

    def _stop(self, reason: str, conn: _Conn | None = None, kind: str = "") -> None:
        with self._robot_lock:
            self._stop_locked(reason, conn, kind)

    def _stop_locked(self, reason: str, conn: _Conn | None = None, kind: str = "") -> None:
        """Stop the motors; a ``kind`` (``watchdog``, ``fault``) stop is reported to ``conn``:
        why, when (server wall clock, and the robot clock of the last sample)."""
        try:
            self.robot.stop()
        finally:
            if not self.motors_stopped:
                log.warning("motors stopped: %s", reason)
            self.motors_stopped = True
            self.stop_events.append((time.monotonic(), reason))
            if conn is not None and kind:
                conn.stopped = {"kind": kind, "reason": reason, "at_unix_s": time.time(),
                                "robot_t_s": self._t_s}

    @staticmethod
    def _send_quiet(sock: socket.socket, msg: dict) -> None:
        try:
            sock.settimeout(0.5)
            sock.sendall(P.encode(msg))
        except OSError:
            pass  # the peer is gone or misbehaving: the error reply is best effort

