"""RemotePlant: the Plant interface over the hardware link (protocol v1).

``make_plant("remote", host=..., port=...)`` drives a robot served by
``python -m madqn.hardware.server`` (or a lab's own server) exactly like a local plant:
the base class guard runs first (a non-finite command is refused, a bend beyond the
robot's limit is clamped), then one ``move`` request goes out and its ``read`` reply is
the Observation. One round trip per control step.

Failures are loud: a server that is gone or silent past ``read_timeout_s`` raises
:class:`ConnectionError` naming host and port, and the connection is dropped; motion
commands are never retried (a reply lost in flight leaves the robot state unknown, so
the next ``reset()`` reconnects and homes). A reply saying the server stopped the motors
(watchdog, driver fault) raises :class:`RobotStopped`; ``reset()`` or ``home()`` goes on.
A control loop slower than ``stall_s`` between a reply and its next request makes the
robot hold (a ``stop``, :mod:`madqn.hardware.guard`), never the watchdog fire.

TLS: with ``tls_ca`` (PEM file of the CA, or of the server's self-signed certificate) the
server's certificate and host name are verified; with ``tls_fingerprint`` (its SHA-256) the
certificate is pinned; with both, both. Neither: plain TCP, fine on loopback only.
"""

from __future__ import annotations

import logging
import socket
import threading
import time

import numpy as np

from madqn.hardware import protocol as P
from madqn.hardware.errors import RemoteError, RobotStopped
from madqn.hardware.guard import (
    STALL_S,
    Keeper,
    LinkTiming,
    StallGuard,
    stall_budget_s,
    start_guard,
)
from madqn.hardware.security import client_context, is_loopback, normalise_fingerprint, open_link
from madqn.plant import DT_S, Observation, Plant, PlantState

log = logging.getLogger("madqn.hardware.client")
__all__ = ["RemoteError", "RemotePlant", "RobotStopped"]
# answers meaning "this server cannot set scenes"; servers older than the scene request
# answer unknown_type
NO_SCENES = ("unsupported", "unknown_type")


class RemotePlant(Plant):
    """A robot behind a TCP server. Cable radius and limits come from the server's hello.

    Timeouts: ``connect_timeout_s`` for the TCP connection, ``read_timeout_s`` for every
    reply except to ``home``, which may drive the motors a long way (``home_timeout_s``),
    and to ``scene``, which may wait for an operator to set the scene up (``scene_timeout_s``).

    Scene: ``payload_g`` (g at the tip), ``scene`` (``"free"``, ``"foam"`` or ``"rod"``) and
    ``scene_params`` (JSON-able scene keyword arguments of the served plant, e.g.
    ``rod_force_N``, ``rod_contacts_s``, ``gravity``, ``foam`` as a dict of Foam fields)
    are sent before the home of every :meth:`reset` (the defaults too, so a run never
    inherits a previous client's scene). If the server cannot set scenes
    (``unsupported``) and the requested one is not the default (0 g, ``"free"``, no
    params), :meth:`reset` raises :class:`RemoteError`; with ``scene_check=False`` it logs
    a warning and goes on in whatever scene the robot is in.

    Security: ``token`` at hello, TLS (module docstring); a TLS failure raises
    :class:`ConnectionError` saying why. ``timing``: the link's :class:`LinkTiming`.

    After :meth:`connect` (or the first :meth:`reset`), ``r_mm``, ``q_limit_mm``,
    ``max_bend_deg`` and ``max_step_mm`` are the served robot's; ``server_info`` holds the
    hello reply and ``last_reply`` the latest ``read`` reply (with its ``seq``).
    """

    name = "remote"

    def __init__(self, host: str = "127.0.0.1", port: int = P.DEFAULT_PORT,
                 token: str | None = None, connect_timeout_s: float = 2.0,
                 read_timeout_s: float = 1.0, dt_s: float = DT_S, home_timeout_s: float = 30.0,
                 payload_g: float = 0.0, scene: str = "free", scene_params: dict | None = None,
                 scene_check: bool = True, scene_timeout_s: float = 300.0,
                 tls_ca: str | None = None, tls_fingerprint: str | None = None,
                 stall_s: float | None = STALL_S):
        super().__init__(dt_s=dt_s)
        self.host = str(host)
        self.port = int(port)
        self.token = token
        self.tls_ca, self.tls_fingerprint = tls_ca, tls_fingerprint
        # built now, so that a missing CA file or a malformed pin fails before any run
        self._tls = (None if tls_ca is None and tls_fingerprint is None
                     else client_context(tls_ca, tls_fingerprint))
        if tls_fingerprint is not None:
            normalise_fingerprint(tls_fingerprint)
        self.connect_timeout_s = float(connect_timeout_s)
        self.read_timeout_s = float(read_timeout_s)
        self.home_timeout_s = float(home_timeout_s)
        self.scene_timeout_s = float(scene_timeout_s)
        # refused now what could not go over the wire at reset()
        P.check_scene_request(payload_g, scene, scene_params)
        self.payload_g, self.scene = float(payload_g), scene
        self.scene_params = dict(scene_params or {})
        self.scene_check = bool(scene_check)
        self.max_step_mm = np.inf
        self.server_info: dict | None = None
        self.last_reply: dict | None = None
        self._sock: socket.socket | None = None
        self._server_q_mm = np.zeros(2)
        self._pending_dq_mm: np.ndarray | None = None
        self._server_clamped = False
        # the watchdog's view of this client: armed from a motion command's reply until a
        # stop, a scene request or the close (madqn.hardware.guard)
        self._armed = False
        self._reply_s = 0.0
        self.stall_s = None if stall_s is None else float(stall_s)  # None: no guard
        self.timing = LinkTiming()
        self._guard: Keeper | StallGuard | None = None
        self._link = threading.Lock()  # one request at a time: the loop's, or the guard's stop
        self._token = 0  # counts requests: the guard stops only if none went out since it armed

    # -- connection ----------------------------------------------------------------------
    @property
    def connected(self) -> bool:
        return self._sock is not None

    def connect(self) -> dict:
        """Open the connection and say hello (no motion); returns the hello reply.

        A server still releasing the previous controlling client answers ``busy`` for a
        moment; hello moves nothing, so it is retried until ``connect_timeout_s``.
        """
        deadline = time.monotonic() + self.connect_timeout_s
        while True:
            try:
                return self._connect_once()
            except RemoteError as exc:
                self.close()
                if exc.code != "busy" or time.monotonic() > deadline:
                    raise
                time.sleep(0.02)

    def _connect_once(self) -> dict:
        if self._sock is not None:
            return self.server_info
        if self._tls is None and not is_loopback(self.host):
            log.warning("the link to %s:%d is not encrypted (set tls_ca or tls_fingerprint)",
                        self.host, self.port)
        sock = open_link(self.host, self.port, self.connect_timeout_s, self.read_timeout_s,
                         self._tls, self.tls_ca, self.tls_fingerprint)
        self._sock = sock
        try:
            info = self._request(P.hello_request(self.token))
            if self.stall_s is not None:
                self._guard = self._start_guard(stall_budget_s(info.get("watchdog_ms"),
                                                               self.stall_s))
        except ConnectionError as exc:
            if self._tls is None:
                raise ConnectionError(f"{exc} (does the server use TLS? then set tls_ca or "
                                      "tls_fingerprint)") from None
            raise
        if info["type"] != "hello" or not isinstance(info.get("limits"), dict):
            self.close()
            raise ConnectionError(f"robot server at {self.host}:{self.port} sent {info!r} "
                                  "in reply to hello")
        security = info.get("security") or {}
        if security.get("insecure"):
            log.warning("the robot server at %s:%d runs with --insecure: %s", self.host,
                        self.port, security.get("warning", ""))
        lim = info["limits"]
        self.r_mm = float(lim["r_mm"])
        self.q_limit_mm = float(lim["q_limit_mm"])
        self.per_motor = bool(lim.get("per_motor", False))
        self.max_step_mm = float(lim["max_step_mm"])
        self.max_bend_deg = float(lim.get("max_bend_deg", np.rad2deg(self.q_limit_mm / self.r_mm)))
        self.server_info = info
        return info

    @property
    def identity(self) -> dict:
        """The served robot's identity and limits (:func:`protocol.robot_identity`)."""
        if self.server_info is None:
            raise ConnectionError(f"not connected to the robot server at {self.host}:"
                                  f"{self.port}; call connect() first")
        return P.robot_identity(self.server_info)

    def close(self) -> None:
        """Close the connection; the server stops the motors when its client leaves."""
        if self._guard is not None:
            self._guard.close()
            self._guard = None
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        self._armed = False

    def _start_guard(self, budget_s: float) -> Keeper | StallGuard:
        link = {"host": self.host, "port": self.port, "token": self.token,
                "tls_ca": self.tls_ca, "tls_fingerprint": self.tls_fingerprint,
                "connect_timeout_s": self.connect_timeout_s, "read_timeout_s": self.read_timeout_s}
        return start_guard(link, budget_s, self._on_stall)

    def _stalled(self, silence_ms: float, measured: bool = False) -> None:
        """A guard's stop after ``silence_ms``; ``measured``: the stop went through
        :meth:`_exchange`, which counted the silence already."""
        t_s = self.last_reply["t_s"] if self.last_reply else None
        self._armed = False
        self.timing.stall(silence_ms / 1000, t_s, measured)
        log.warning("the control loop was silent %.0f ms after the step at t=%s s: sent stop "
                    "(the robot held; the next move resumed)", silence_ms, t_s)

    def _on_stall(self, token: int) -> None:
        """The guard's deadline passed: if no request went out since, send ``stop`` (the
        robot holds; the next ``move`` resumes). Runs on the guard's thread."""
        with self._link:
            if token != self._token or not self._armed or self._sock is None:
                return  # a request went out meanwhile, or the link is gone
            silence_ms = 1000 * (time.monotonic() - self._reply_s)
            try:
                self._exchange(P.stop_request(), self.read_timeout_s)
            except (ConnectionError, RemoteError) as exc:
                log.warning("stall stop after %.0f ms failed: %s", silence_ms, exc)
                return
            self._stalled(silence_ms, measured=True)

    def _request(self, msg: dict, timeout_s: float | None = None) -> dict:
        """One request, one reply within ``timeout_s`` (default ``read_timeout_s``).

        Transport failures drop the connection and raise :class:`ConnectionError`.
        """
        timeout_s = self.read_timeout_s if timeout_s is None else timeout_s
        with self._link:
            if self._guard is not None and msg["type"] in ("move", "home"):
                # a move's reply comes after one period, a home's when the robot is straight
                allow_s = self.dt_s if msg["type"] == "move" else timeout_s
                self._guard.expect(self._token + 1, allow_s)
            elif self._guard is not None:
                self._guard.disarm()
            return self._exchange(msg, timeout_s)

    def _exchange(self, msg: dict, timeout_s: float) -> dict:
        """:meth:`_request`'s send and receive, with the link held."""
        if self._sock is None:
            raise ConnectionError(f"not connected to the robot server at {self.host}:{self.port}"
                                  "; call reset() to connect and home")
        where = f"robot server at {self.host}:{self.port}"
        for token, silence_ms in self._guard.reports() if self._guard is not None else ():
            if token == self._token and self._armed:  # no request since: the robot held
                self._stalled(silence_ms)
        self._token += 1
        self.timing.request(msg["type"], time.monotonic(), self._reply_s if self._armed else None,
                            self.last_reply["t_s"] if self.last_reply else None)
        try:
            self._sock.settimeout(timeout_s)
            reply = P.exchange(self._sock, msg)
        except TimeoutError:
            self.close()
            raise ConnectionError(f"{where} did not answer {msg['type']!r} within "
                                  f"{timeout_s:g} s") from None
        except (OSError, EOFError) as exc:
            self.close()
            raise ConnectionError(f"lost the {where} during {msg['type']!r}: {exc}") from None
        except P.FrameError as exc:
            self.close()
            raise ConnectionError(f"{where} sent a broken frame: {exc}") from None
        self._reply_s = time.monotonic()
        if msg["type"] in ("move", "home") and reply["type"] == "read":
            self._armed = True
            if self._guard is not None:
                self._guard.arm(self._token)
        elif msg["type"] in ("stop", "scene"):  # both stop the motors
            self._armed = False
        if reply["type"] == "error":
            if reply.get("fatal"):
                self.close()
            err = RemoteError(str(reply.get("code")), str(reply.get("message")),
                              bool(reply.get("fatal")))
            err.stopped = reply.get("stopped")
            raise err
        return reply

    def _read_request(self, msg: dict, timeout_s: float | None = None) -> dict:
        try:
            reply = self._request(msg, timeout_s)
        except RemoteError as exc:
            if exc.code == "stopped" and isinstance(exc.stopped, dict):
                raise RobotStopped(f"the robot server at {self.host}:{self.port}",
                                   exc.stopped) from None
            raise
        stopped = reply.get("stopped")
        if isinstance(stopped, dict):
            where = f"the robot server at {self.host}:{self.port}"
            if msg["type"] != "home":  # a home is how the client goes on after a stop
                raise RobotStopped(where, stopped)
            log.info("%s had stopped the motors (%s); homed", where, stopped.get("reason"))
        if reply["type"] != "read":
            raise RemoteError("bad_field", f"expected a read reply, got {reply['type']!r}", False)
        P.check_read_reply(reply)
        self.last_reply = reply
        self._server_q_mm = np.asarray(reply["q_mm"], dtype=float)
        self._server_clamped = bool(reply.get("clamped", False))
        self.q_mm = self._server_q_mm.copy()
        self.t_s = float(reply["t_s"])
        return reply

    # -- the Plant interface -------------------------------------------------------------
    def reset(self, seed: int | None = None) -> Observation:
        """Connect if needed, say hello, home with a restart of the robot's clock.

        ``seed`` goes to the server, so a served simulated plant draws the same noise as a
        local one with that seed.
        """
        self.connect()
        self._set_scene()
        reply = self._read_request(P.home_request(reset=True, seed=seed), self.home_timeout_s)
        return self._observe(self._state(reply))

    @property
    def default_scene(self) -> bool:
        """No payload, free space, no scene parameters: what a robot without scenes runs."""
        return self.payload_g == 0.0 and self.scene == "free" and not self.scene_params

    def _set_scene(self) -> None:
        """Send the ``scene`` request; see the class docstring for ``unsupported``."""
        try:
            self._request(P.scene_request(self.payload_g, self.scene, self.scene_params),
                          self.scene_timeout_s)
        except RemoteError as exc:
            if exc.code not in NO_SCENES:
                raise
            if self.default_scene:
                return  # a robot that cannot set scenes is taken to be in the default one
            want = (f"scene {self.scene!r} with payload {self.payload_g:g} g and params "
                    f"{self.scene_params}")
            if self.scene_check:
                raise RemoteError("unsupported", f"the robot at {self.host}:{self.port} cannot "
                                  f"set {want} ({exc}); set it up by hand and run with the "
                                  "default scene, or pass scene_check=False "
                                  "(plant.scene_check=false)", False) from None
            log.warning("the robot at %s:%d cannot set %s (%s); going on in its own scene",
                        self.host, self.port, want, exc)

    def home(self) -> Observation:
        """Drive the robot straight (q = 0); the clock goes on."""
        reply = self._read_request(P.home_request(reset=False), self.home_timeout_s)
        return self._observe(self._state(reply))

    def hold(self) -> None:
        """Send ``stop`` if the robot is commanded: it holds its pose and the watchdog is
        disarmed until the next ``step`` or ``home``. The control loop calls this before
        work between control steps that may outlast the watchdog (the end of a run)."""
        if self._armed and self._sock is not None:
            self._read_request(P.stop_request())

    def step(self, dq_mm) -> Observation:
        """The base class guard, then one ``move`` round trip (see :meth:`_solve`).

        Raises ``ValueError`` for an increment over the robot's ``max_step_mm`` on an axis
        (the server would refuse it) and :class:`RemoteError` if the server refuses the move;
        either way the robot did not move and ``q_mm`` / ``t_s`` stay the server's.
        """
        dq = np.asarray(dq_mm, dtype=float)
        if dq.shape == (2,) and np.any(np.abs(dq) > self.max_step_mm + P.ROUNDOFF_MM):
            raise ValueError(f"increment {dq.tolist()} mm exceeds the robot's "
                             f"{self.max_step_mm} mm per axis per step")
        # kept so that _solve sends the very increment the caller gave: the served plant then
        # adds it to the same q as a local plant, and clamps it the same way, bit for bit
        self._pending_dq_mm = dq
        try:
            return super().step(dq)
        except RemoteError:
            self.q_mm = self._server_q_mm.copy()
            self.t_s = float(self.last_reply["t_s"]) if self.last_reply else 0.0
            raise
        finally:
            self._pending_dq_mm = None

    def _reset_model(self, rng: np.random.Generator) -> None:
        """Nothing local: the server resets its robot on ``home`` with ``reset``."""

    def _solve(self, q_mm: np.ndarray) -> PlantState:
        dq = self._pending_dq_mm
        if not np.all(np.isfinite(dq)):
            return self._state(self._read_request(P.move_request([0.0, 0.0])))  # refused: hold
        # the guard clamped the command to the cable limit: ask the robot to clamp the same way
        clamp = not np.array_equal(self._server_q_mm + dq, q_mm)
        return self._state(self._read_request(P.move_request(dq, clamp=clamp)))

    def _observe(self, st: PlantState, clamped: bool = False, refused: bool = False):
        return super()._observe(st, clamped=clamped or self._server_clamped, refused=refused)

    @staticmethod
    def _state(reply: dict) -> PlantState:
        tip, bb = np.asarray(reply["tip_mm"], dtype=float), reply.get("backbone_mm")
        return PlantState(tip, tip, float(reply.get("contact_N") or 0.0),
                          None if bb is None else np.asarray(bb, dtype=float),
                          float(reply.get("payload_g") or 0.0))
