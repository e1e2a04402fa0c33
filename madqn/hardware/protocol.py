"""Wire protocol of the hardware link (version 1; full specification: docs/hardware-protocol.md).

A frame is a 4-byte big-endian unsigned length ``n`` followed by ``n`` bytes of a UTF-8
JSON object with a string field ``"type"``; ``1 <= n <= MAX_FRAME_BYTES``. Requests go
client -> server (``hello``, ``home``, ``move``, ``read``, ``stop`` and the optional
``scene``); every request gets exactly one reply (``hello``, ``read``, ``scene`` or
``error``), in order.

This module is pure: it encodes and decodes frames and validates message fields. It
raises :class:`FrameError` for broken framing (the connection must be closed) and
:class:`MessageError` for a well-framed message with bad content (answered with an error,
the connection stays usable).
"""

from __future__ import annotations

import math
import socket
import struct
from dataclasses import dataclass, field
from typing import Any

import orjson

PROTOCOL_VERSION = 1
MAX_FRAME_BYTES = 64 * 1024
HEADER = struct.Struct(">I")
DEFAULT_PORT = 5555
MAX_SEED = 2**63 - 1
# limits are checked with this allowance for float round-off (q + dq - q != dq in floats)
ROUNDOFF_MM = 1e-9

REQUEST_TYPES = ("hello", "home", "move", "read", "stop", "scene")
REPLY_TYPES = ("hello", "read", "scene", "stop", "error")
# a hello's role: "control" claims the robot; "guard" may only send stop (section 5)
ROLES = ("control", "guard")
# scene names a ``scene`` request may carry (madqn.robot.scene.SCENES); a robot that cannot
# model one of them answers ``unsupported``
SCENE_NAMES = ("free", "foam", "rod")

# error code -> does the server close the connection after sending it
ERROR_CODES: dict[str, bool] = {
    "bad_frame": True,  # length prefix 0 or over MAX_FRAME_BYTES, or a frame cut short
    "bad_json": True,  # payload is not UTF-8 JSON, not an object, or has no string "type"
    "version_mismatch": True,
    "unauthorized": True,  # missing or wrong token at hello
    "rate_limited": True,  # too many failed hellos from this peer IP; retry later
    "busy": True,  # another client controls the robot
    "hello_required": False,  # a command before a successful hello
    "guard_only": False,  # a guard connection sent something other than stop
    "not_homed": False,  # move or read before the session's first home
    "unknown_type": False,
    "bad_field": False,  # missing field, wrong type, non-finite number
    "step_limit": False,  # increment over limits.max_step_mm on an axis
    "range_limit": False,  # the move would leave the cable disk limits.q_limit_mm
    "robot_fault": False,  # the robot driver raised; the robot was stopped
    "unsupported": False,  # the robot cannot set up the requested scene (or any scene)
    "bad_request": False,  # a scene request with invalid values, names or params keys
    "stopped": False,  # a move after a watchdog or fault stop: home first (see "stopped")
}


class FrameError(Exception):
    """Broken framing: the byte stream cannot be trusted any more; close the connection."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code = code


class MessageError(Exception):
    """A well-framed message with bad content; carries the protocol error ``code``."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code = code


# -- framing -----------------------------------------------------------------------------
def encode(msg: dict[str, Any]) -> bytes:
    """Frame one message: header + JSON bytes. Numpy arrays are written as lists."""
    body = orjson.dumps(msg, option=orjson.OPT_SERIALIZE_NUMPY)
    if len(body) > MAX_FRAME_BYTES:
        raise ValueError(f"message of {len(body)} bytes exceeds {MAX_FRAME_BYTES}")
    return HEADER.pack(len(body)) + body


def frame_length(header: bytes) -> int:
    """Payload length from a 4-byte header; :class:`FrameError` if out of range."""
    (n,) = HEADER.unpack(header)
    if n == 0 or n > MAX_FRAME_BYTES:
        raise FrameError("bad_frame", f"frame length {n} outside 1..{MAX_FRAME_BYTES} bytes")
    return n


def decode_body(body: bytes) -> dict[str, Any]:
    """Parse a frame payload into a message dict with a string ``type``."""
    try:
        msg = orjson.loads(body)
    except orjson.JSONDecodeError as exc:
        raise FrameError("bad_json", f"payload is not valid JSON: {exc}") from None
    if not isinstance(msg, dict):
        raise FrameError("bad_json", f"payload must be a JSON object, got {type(msg).__name__}")
    if not isinstance(msg.get("type"), str):
        raise FrameError("bad_json", 'message has no string field "type"')
    return msg


def exchange(sock: socket.socket, msg: dict[str, Any]) -> dict[str, Any]:
    """One request, one reply over ``sock`` (blocking, the socket's timeout)."""
    sock.sendall(encode(msg))
    header = recv_exact(sock, HEADER.size)
    return decode_body(recv_exact(sock, frame_length(header)))


def recv_exact(sock: socket.socket, n: int) -> bytes:
    """Exactly ``n`` bytes from ``sock``; EOFError when the peer closes first."""
    buf = bytearray()
    while len(buf) < n:
        chunk = sock.recv(n - len(buf))
        if not chunk:
            raise EOFError("the server closed the connection")
        buf += chunk
    return bytes(buf)


def decode(frame: bytes) -> dict[str, Any]:
    """Decode one complete frame (header + payload), e.g. for tests and log replay."""
    if len(frame) < HEADER.size:
        raise FrameError("bad_frame", "frame shorter than its 4-byte header")
    n = frame_length(frame[: HEADER.size])
    if len(frame) != HEADER.size + n:
        raise FrameError("bad_frame", f"header says {n} bytes, frame has {len(frame) - 4}")
    return decode_body(frame[HEADER.size:])


# -- field checks ------------------------------------------------------------------------
def _number(msg: dict, key: str) -> float:
    v = msg.get(key)
    # bool is an int subclass in Python but not a number on the wire
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise MessageError("bad_field", f'"{key}" must be a number, got {v!r}')
    if not math.isfinite(v):
        raise MessageError("bad_field", f'"{key}" must be finite, got {v!r}')
    return float(v)


def _vector(msg: dict, key: str, n: int) -> list[float]:
    v = msg.get(key)
    if not isinstance(v, list) or len(v) != n:
        raise MessageError("bad_field", f'"{key}" must be a list of {n} numbers, got {v!r}')
    return [_number({key: x}, key) for x in v]


def _optional(msg: dict, key: str, kind: type) -> Any:
    v = msg.get(key)
    if v is None:
        return None
    if (isinstance(v, bool) and kind is not bool) or not isinstance(v, kind):
        raise MessageError("bad_field", f'"{key}" must be {kind.__name__} or null, got {v!r}')
    return v


@dataclass(frozen=True)
class Request:
    """A validated request. ``dq_mm``/``clamp`` only for move; ``reset``/``seed`` for home;
    ``payload_g`` (g), ``scene`` and ``params`` (scene keyword arguments) for scene."""

    type: str
    version: int | None = None
    token: str | None = None
    client: str | None = None
    role: str = "control"
    dq_mm: tuple[float, float] | None = None
    clamp: bool = False
    reset: bool = False
    seed: int | None = None
    payload_g: float = 0.0
    scene: str = "free"
    params: dict[str, Any] = field(default_factory=dict)


def parse_request(msg: dict[str, Any]) -> Request:
    """Check a decoded client message field by field; :class:`MessageError` on bad content."""
    kind = msg["type"]
    if kind not in REQUEST_TYPES:
        raise MessageError("unknown_type",
                           f"unknown message type {kind!r}; valid: {', '.join(REQUEST_TYPES)}")
    if kind == "hello":
        version = msg.get("version")
        if isinstance(version, bool) or not isinstance(version, int):
            raise MessageError("bad_field", f'"version" must be an integer, got {version!r}')
        role = _optional(msg, "role", str) or "control"
        if role not in ROLES:
            raise MessageError("bad_field", f'"role" must be one of {", ".join(ROLES)}, '
                               f"got {role!r}")
        return Request(kind, version=version, token=_optional(msg, "token", str),
                       client=_optional(msg, "client", str), role=role)
    if kind == "move":
        dq = _vector(msg, "dq_mm", 2)
        return Request(kind, dq_mm=(dq[0], dq[1]), clamp=bool(_optional(msg, "clamp", bool)))
    if kind == "home":
        reset = _optional(msg, "reset", bool)
        seed = _optional(msg, "seed", int)
        if seed is not None and not 0 <= seed <= MAX_SEED:
            raise MessageError("bad_field", f'"seed" must be in 0..2**63-1, got {seed}')
        return Request(kind, reset=bool(reset), seed=seed)
    if kind == "scene":
        return _parse_scene(msg)
    return Request(kind)


def _parse_scene(msg: dict[str, Any]) -> Request:
    """Types are ``bad_field``; a negative payload or an unknown scene name ``bad_request``."""
    payload_g = 0.0 if msg.get("payload_g") is None else _number(msg, "payload_g")
    if payload_g < 0:
        raise MessageError("bad_request", f'"payload_g" must be >= 0 g, got {payload_g!r}')
    scene = _optional(msg, "scene", str)
    scene = "free" if scene is None else scene
    if scene not in SCENE_NAMES:
        raise MessageError("bad_request",
                           f"unknown scene {scene!r}; valid names: {', '.join(SCENE_NAMES)}")
    params = _optional(msg, "params", dict)
    return Request("scene", payload_g=payload_g, scene=scene,
                   params={} if params is None else params)


# -- message builders (both sides use these, so field names live in one place) -----------
def hello_request(token: str | None = None, client: str = "madqn", role: str = "control"
                  ) -> dict[str, Any]:
    return {"type": "hello", "version": PROTOCOL_VERSION, "token": token, "client": client,
            "role": role}


def stop_reply() -> dict[str, Any]:
    """The reply to a guard connection's ``stop``: the motors are stopped."""
    return {"type": "stop", "motors_stopped": True}


def hello_reply(robot: str, limits: dict[str, float], watchdog_ms: float,
                security: dict[str, Any] | None = None,
                identity: dict[str, Any] | None = None) -> dict[str, Any]:
    """``security``: ``tls`` and ``token`` (bools: encrypted link, token checked),
    ``insecure`` (the server runs with ``--insecure``) and, if so, a ``warning`` string.
    ``identity``: what tells this robot from another (``name``, ``serial``, ``length_mm``,
    ``calibration_sha256``; :meth:`madqn.hardware.driver.Robot.identity`)."""
    return {"type": "hello", "version": PROTOCOL_VERSION, "robot": robot, "limits": limits,
            "watchdog_ms": watchdog_ms,
            "security": security or {"tls": False, "token": False, "insecure": False},
            "identity": identity or {"name": robot}}


def move_request(dq_mm, clamp: bool = False) -> dict[str, Any]:
    return {"type": "move", "dq_mm": [float(dq_mm[0]), float(dq_mm[1])], "clamp": clamp}


def home_request(reset: bool = False, seed: int | None = None) -> dict[str, Any]:
    return {"type": "home", "reset": reset, "seed": seed}


def stop_request() -> dict[str, Any]:
    return {"type": "stop"}


def scene_request(payload_g: float = 0.0, scene: str = "free",
                  params: dict[str, Any] | None = None) -> dict[str, Any]:
    """Ask for a payload (g), scene name and scene keyword arguments from the next reset."""
    return {"type": "scene", "payload_g": float(payload_g), "scene": scene,
            "params": {} if params is None else params}


def check_scene_request(payload_g: float, scene: str, params: dict | None) -> None:
    """A client's check of what it will ask for: ValueError for a bad payload or scene
    name, TypeError for ``params`` that are not JSON-able."""
    if not (isinstance(payload_g, int | float) and math.isfinite(payload_g) and payload_g >= 0):
        raise ValueError(f"payload_g must be finite and >= 0 g, got {payload_g!r}")
    if scene not in SCENE_NAMES:
        raise ValueError(f"unknown scene {scene!r}; valid names: {', '.join(SCENE_NAMES)}")
    try:
        encode(scene_request(payload_g, scene, params))
    except TypeError as exc:
        raise TypeError(f"scene_params must be JSON-able: {exc}") from None


def robot_identity(hello: dict[str, Any]) -> dict[str, Any]:
    """What tells a served robot from any other, from its hello reply: its ``identity``
    (name, serial, segment length, calibration hash) and ``limits``; a server that sends
    no identity is known by its ``robot`` name."""
    return {"identity": hello.get("identity") or {"name": hello.get("robot")},
            "limits": hello["limits"]}


def scene_reply(payload_g: float, scene: str, params: dict[str, Any]) -> dict[str, Any]:
    """Acknowledge a scene request: it takes effect at the next ``home`` with ``reset``."""
    return {"type": "scene", "payload_g": float(payload_g), "scene": scene, "params": params}


def error_reply(code: str, message: str) -> dict[str, Any]:
    if code not in ERROR_CODES:
        raise ValueError(f"unknown error code {code!r}")
    return {"type": "error", "code": code, "message": message, "fatal": ERROR_CODES[code]}


READ_FIELDS = ("seq", "t_s", "tip_mm", "q_mm", "motors_mm")


def check_read_reply(msg: dict[str, Any]) -> dict[str, Any]:
    """Validate a ``read`` reply on the client side; returns it unchanged."""
    seq = msg.get("seq")
    if isinstance(seq, bool) or not isinstance(seq, int):
        raise MessageError("bad_field", f'"seq" must be an integer, got {seq!r}')
    _number(msg, "t_s")
    _vector(msg, "tip_mm", 3)
    _vector(msg, "q_mm", 2)
    _vector(msg, "motors_mm", 4)
    for key in ("contact_N", "payload_g"):
        if msg.get(key) is not None:
            _number(msg, key)
    bb = msg.get("backbone_mm")
    if bb is not None and not (isinstance(bb, list) and all(
            isinstance(p, list) and len(p) == 3 for p in bb)):
        raise MessageError("bad_field", '"backbone_mm" must be a list of [x, y, z] or null')
    return msg
