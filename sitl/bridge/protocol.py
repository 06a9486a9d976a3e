"""The JSON SITL backend's wire format (ArduPilot ``libraries/SITL/examples/JSON/readme.md``).

The firmware sends, little-endian (x86 SITL, packed C struct): ``uint16 magic, uint16
frame_rate, uint32 frame_count, uint16 pwm[16]`` with magic 18458 (40 bytes), or ``pwm[32]``
with magic 29569 (72 bytes, ``SERVO_32_ENABLE 1``).  The physics answers with one line of
JSON, preceded and terminated by a newline: ``timestamp`` (s, absolute physics time), ``imu``
{``gyro`` rad/s body, ``accel_body`` m/s^2 body}, ``position`` NED m, ``velocity`` NED m/s and
``attitude`` (roll, pitch, yaw rad) or ``quaternion``.
"""
from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass

MAGIC_16 = 18458
MAGIC_32 = 29569
_HEADER = struct.Struct("<HHI")
_SIZES = {MAGIC_16: _HEADER.size + 2 * 16, MAGIC_32: _HEADER.size + 2 * 32}


class BadDatagram(ValueError):
    """A datagram that is not a servo frame of ArduPilot's format; the text says why."""


@dataclass(frozen=True)
class ServoFrame:
    magic: int
    frame_rate_hz: int
    frame_count: int
    pwm_us: tuple[int, ...]   # SERVO1.. in microseconds (0: no pulses on that output)


def decode_servo_frame(data: bytes) -> ServoFrame:
    if len(data) < 2:
        raise BadDatagram(f"{len(data)} bytes: too short for a magic number")
    magic = struct.unpack_from("<H", data)[0]
    size = _SIZES.get(magic)
    if size is None:
        raise BadDatagram(f"{len(data)} bytes, magic {magic}: not {MAGIC_16} (16 channels) or {MAGIC_32} (32 channels)")
    if len(data) != size:
        raise BadDatagram(f"{len(data)} bytes with magic {magic}: that magic's frame has {size}")
    _, rate, count = _HEADER.unpack_from(data)
    if rate == 0:
        raise BadDatagram(f"frame {count} with frame_rate 0 Hz: no time step to take")
    n = (size - _HEADER.size) // 2
    return ServoFrame(magic, rate, count, struct.unpack_from(f"<{n}H", data, _HEADER.size))


def encode_servo_frame(frame_rate_hz: int, frame_count: int, pwm_us, magic: int = MAGIC_16) -> bytes:
    """The firmware's side, for tests and fake senders."""
    n = (_SIZES[magic] - _HEADER.size) // 2
    pwm = list(pwm_us) + [0] * (n - len(pwm_us))
    return _HEADER.pack(magic, frame_rate_hz, frame_count) + struct.pack(f"<{n}H", *pwm[:n])


@dataclass(frozen=True)
class BodyState:
    """What the firmware's sensors are simulated from (ArduPilot's frames: NED, body FRD)."""
    timestamp_s: float
    gyro_rad_s: tuple[float, float, float]          # body roll, pitch, yaw rates
    accel_body_m_s2: tuple[float, float, float]     # specific force: (0, 0, -g) at rest
    position_ned_m: tuple[float, float, float]
    velocity_ned_m_s: tuple[float, float, float]
    attitude_rad: tuple[float, float, float]        # roll, pitch, yaw (yaw in -pi..pi)


def _r(v: float) -> float:
    return round(v, 7)   # 0.1 um, 0.1 urad: far under any sensor's noise; keeps the line short


def encode_state(s: BodyState) -> bytes:
    body = {"timestamp": round(s.timestamp_s, 9),
            "imu": {"gyro": [_r(v) for v in s.gyro_rad_s], "accel_body": [_r(v) for v in s.accel_body_m_s2]},
            "position": [_r(v) for v in s.position_ned_m],
            "attitude": [_r(v) for v in s.attitude_rad],
            "velocity": [_r(v) for v in s.velocity_ned_m_s]}
    if not all(math.isfinite(v) for vec in (s.gyro_rad_s, s.accel_body_m_s2, s.position_ned_m,
                                            s.velocity_ned_m_s, s.attitude_rad) for v in vec):
        raise ValueError(f"non-finite plant state at t={s.timestamp_s:.3f} s: {s}")
    # compact: SIM_JSON.cpp skips the key and its '":' and then sscanf's "[%f, %f, %f]" must meet
    # the '[' at once (a space after the colon fails: "Failed to parse Vector3f for imu/gyro")
    return ("\n" + json.dumps(body, separators=(",", ":")) + "\n").encode("ascii")


def decode_state(line: bytes) -> dict:
    """The firmware's side of the reply (tests)."""
    return json.loads(line.strip())
