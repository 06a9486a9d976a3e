"""The JSON backend's wire format, as ArduPilot's readme and SIM_JSON.cpp define it."""
from __future__ import annotations

import json
import struct

import pytest

from sitl.bridge.protocol import (MAGIC_16, MAGIC_32, BadDatagram, BodyState, decode_servo_frame, encode_servo_frame,
                                  encode_state)


def test_sixteen_channel_frame_is_the_readme_struct():
    data = struct.pack("<HHI16H", 18458, 400, 123456, *range(1000, 1016))
    assert len(data) == 40
    f = decode_servo_frame(data)
    assert (f.magic, f.frame_rate_hz, f.frame_count) == (MAGIC_16, 400, 123456)
    assert f.pwm_us == tuple(range(1000, 1016))


def test_thirty_two_channel_frame_with_its_own_magic():
    data = struct.pack("<HHI32H", 29569, 1200, 7, *range(1100, 1132))
    assert len(data) == 72
    f = decode_servo_frame(data)
    assert (f.magic, f.frame_rate_hz, f.frame_count, len(f.pwm_us)) == (MAGIC_32, 1200, 7, 32)
    assert f.pwm_us[31] == 1131
    assert decode_servo_frame(encode_servo_frame(1200, 7, range(1100, 1132), MAGIC_32)) == f


@pytest.mark.parametrize("data, why", [
    (b"", "0 bytes: too short"),
    (b"hello world, not a servo frame", "magic 25960: not 18458 (16 channels) or 29569 (32 channels)"),
    (struct.pack("<HHI16H", 18458, 400, 1, *[1500] * 16)[:-2], "38 bytes with magic 18458: that magic's frame has 40"),
    (struct.pack("<HHI16H", 29569, 400, 1, *[1500] * 16), "40 bytes with magic 29569: that magic's frame has 72"),
    (struct.pack("<HHI16H", 18458, 0, 5, *[1500] * 16), "frame 5 with frame_rate 0 Hz"),
])
def test_bad_datagrams_say_why(data, why):
    with pytest.raises(BadDatagram, match=why.replace("(", r"\(").replace(")", r"\)")):
        decode_servo_frame(data)


def test_state_line_is_compact_json_between_newlines():
    s = BodyState(12.5, (0.0, 0.0, 0.1), (0.2, 0.0, -9.80665), (3.0, -4.0, 0.0), (1.0, 0.5, 0.0), (0.0, 0.0, 1.5))
    line = encode_state(s)
    assert line.startswith(b"\n") and line.endswith(b"\n") and line.count(b"\n") == 2
    # SIM_JSON.cpp: after '"gyro":' comes '[' at once (sscanf "[%f, %f, %f]"); no space after ':'
    assert b'"gyro":[0.0,0.0,0.1]' in line and b": " not in line
    d = json.loads(line)
    assert d == {"timestamp": 12.5, "imu": {"gyro": [0.0, 0.0, 0.1], "accel_body": [0.2, 0.0, -9.80665]},
                 "position": [3.0, -4.0, 0.0], "attitude": [0.0, 0.0, 1.5], "velocity": [1.0, 0.5, 0.0]}


def test_non_finite_state_is_refused_not_sent():
    s = BodyState(1.0, (0.0, 0.0, float("nan")), (0.0, 0.0, -9.8), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="non-finite plant state"):
        encode_state(s)
