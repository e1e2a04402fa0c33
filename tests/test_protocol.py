"""Wire protocol v1: framing and message validation, without sockets."""

from __future__ import annotations

import math

import numpy as np
import orjson
import pytest
from hypothesis import given
from hypothesis import strategies as st

from madqn.hardware import protocol as P
from madqn.hardware.server import Reading, reading_message

READING = Reading(t_s=0.1, tip_mm=np.array([1.0, 2.0, 29.0]), q_mm=np.array([0.2, 0.4]),
                  motors_mm=np.array([0.4, 0.2, -0.4, -0.2]), contact_N=0.5, payload_g=10.0,
                  backbone_mm=np.zeros((17, 3)), clamped=False)

MESSAGES = [
    P.hello_request(token="secret", client="test"),
    P.home_request(reset=True, seed=7),
    P.home_request(),
    P.move_request([0.1, -0.2]),
    P.move_request(np.array([0.05, 0.0]), clamp=True),
    {"type": "read"},
    {"type": "stop"},
    P.hello_reply("cc", {"q_limit_mm": 5.1, "max_step_mm": 0.2, "r_mm": 3.25, "dt_s": 0.05},
                  250.0),
    reading_message(READING, 3),
    P.error_reply("step_limit", "too far"),
]


@pytest.mark.parametrize("msg", MESSAGES, ids=lambda m: m["type"])
def test_round_trip_every_message(msg):
    frame = P.encode(msg)
    assert int.from_bytes(frame[:4], "big") == len(frame) - 4
    back = P.decode(frame)
    assert back == orjson.loads(orjson.dumps(msg, option=orjson.OPT_SERIALIZE_NUMPY))
    if "limits" not in back and back["type"] in P.REQUEST_TYPES:
        P.parse_request(back)  # every request the builders make is valid
    if back["type"] == "read" and "seq" in back:
        assert P.check_read_reply(back)["seq"] == 3


def test_example_bytes_in_the_doc():
    assert P.encode({"type": "read"}) == b'\x00\x00\x00\x0f{"type":"read"}'
    assert P.encode(P.move_request([0.1, -0.2])) == (
        b'\x00\x00\x00\x30{"type":"move","dq_mm":[0.1,-0.2],"clamp":false}')


def test_floats_survive_exactly():
    x = [0.1 + 0.2, 1 / 3]
    assert P.decode(P.encode(P.move_request(x)))["dq_mm"] == x


@pytest.mark.parametrize("header", [b"\x00\x00\x00\x00", b"\xff\xff\xff\xff",
                                    (P.MAX_FRAME_BYTES + 1).to_bytes(4, "big")])
def test_bad_lengths(header):
    with pytest.raises(P.FrameError) as err:
        P.frame_length(header)
    assert err.value.code == "bad_frame"


def test_encode_refuses_oversize():
    with pytest.raises(ValueError):
        P.encode({"type": "read", "pad": "x" * P.MAX_FRAME_BYTES})


@pytest.mark.parametrize("body", [b"{", b"\xff\xfe", b"[1, 2]", b'"read"', b"{}",
                                  b'{"type": 3}', b'{"type":"move","dq_mm":[NaN,0]}',
                                  b'{"type":"move","dq_mm":[Infinity,0]}',
                                  b'{"type":"move","dq_mm":[1e999,0]}'])
def test_bad_payloads_are_frame_errors(body):
    with pytest.raises(P.FrameError) as err:
        P.decode_body(body)
    assert err.value.code == "bad_json"


@pytest.mark.parametrize("msg, code", [
    ({"type": "dance"}, "unknown_type"),
    ({"type": "hello"}, "bad_field"),
    ({"type": "hello", "version": "1"}, "bad_field"),
    ({"type": "hello", "version": True}, "bad_field"),
    ({"type": "hello", "version": 1, "token": 5}, "bad_field"),
    ({"type": "move"}, "bad_field"),
    ({"type": "move", "dq_mm": "0.1,0.1"}, "bad_field"),
    ({"type": "move", "dq_mm": [0.1]}, "bad_field"),
    ({"type": "move", "dq_mm": [True, 0.0]}, "bad_field"),
    ({"type": "move", "dq_mm": [None, 0.0]}, "bad_field"),
    ({"type": "move", "dq_mm": [math.nan, 0.0]}, "bad_field"),
    ({"type": "move", "dq_mm": [0.0, -math.inf]}, "bad_field"),
    ({"type": "move", "dq_mm": [0.1, 0.1], "clamp": "yes"}, "bad_field"),
    ({"type": "home", "seed": 1.5}, "bad_field"),
    ({"type": "home", "seed": -1}, "bad_field"),
    ({"type": "home", "reset": 1}, "bad_field"),
])
def test_bad_fields(msg, code):
    with pytest.raises(P.MessageError) as err:
        P.parse_request(msg)
    assert err.value.code == code


def test_parse_valid_requests():
    assert P.parse_request(P.move_request([0.1, -0.2])).dq_mm == (0.1, -0.2)
    home = P.parse_request(P.home_request(reset=True, seed=3))
    assert (home.reset, home.seed) == (True, 3)
    assert P.parse_request({"type": "move", "dq_mm": [0, 1]}).dq_mm == (0.0, 1.0)


def test_error_codes_say_whether_fatal():
    assert P.error_reply("busy", "x")["fatal"] is True
    assert P.error_reply("range_limit", "x")["fatal"] is False
    with pytest.raises(ValueError):
        P.error_reply("oops", "x")


@given(st.binary(max_size=200))
def test_random_bytes_never_crash_the_decoder(data):
    try:
        msg = P.decode(data)
    except P.FrameError:
        return
    assert isinstance(msg, dict) and "type" in msg  # anything else is a FrameError
    try:
        P.parse_request(msg)
    except P.MessageError:
        pass
