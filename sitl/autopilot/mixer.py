"""From pilot input to servo outputs, the way ArduPilot maps SERVOn_FUNCTION.

Rover: steering = RCMAP_ROLL channel, throttle = RCMAP_THROTTLE channel, normalised about
RCn_TRIM with RCn_DZ; functions 26 GroundSteering, 70 Throttle, 73/74 ThrottleLeft/Right
(skid steering, steering keeps priority when saturated), 51-66 RCIN1-16 passthrough.
Sub: this SITL's frame for the 2-DOF AUV gives Motor1 (33) forward (ch5), Motor2 (34) roll
(ch2), Motor3 yaw (ch4), Motor4 lateral (ch6), Motor5 throttle/heave (ch3), Motor6 pitch (ch1).
Function 0 (unassigned) outputs what MAV_CMD_DO_SET_SERVO last set, else nothing (0).

SITL choices, stated: disarmed, or in a mode other than the manual ones (HOLD and the
autopilot modes this SITL does not fly), every assigned output sits at its trim and
DO_SET_SERVO channels at trim too.
"""
from __future__ import annotations

from sitl.autopilot.params import MAX_SERVO_CHANNELS, ParamTable

GROUND_STEERING, THROTTLE, THROTTLE_LEFT, THROTTLE_RIGHT = 26, 70, 73, 74
RCIN1, RCIN16 = 51, 66
MOTOR1, MOTOR8 = 33, 40
SUB_MOTOR_AXES = {33: "forward", 34: "roll", 35: "yaw", 36: "lateral", 37: "throttle", 38: "pitch"}
SUB_AXIS_CHANNEL = {"pitch": 1, "roll": 2, "throttle": 3, "yaw": 4, "forward": 5, "lateral": 6}


def normalize_rc(pwm: int | None, ch: int, p: ParamTable) -> float:
    """-1 .. 1 about trim, with the channel's dead zone; a missing input counts as trim."""
    if pwm is None:
        return 0.0
    trim, lo, hi, dz = p[f"RC{ch}_TRIM"], p[f"RC{ch}_MIN"], p[f"RC{ch}_MAX"], p[f"RC{ch}_DZ"]
    if abs(pwm - trim) <= dz:
        return 0.0
    if pwm > trim:
        return min(1.0, (pwm - trim - dz) / max(1.0, hi - trim - dz))
    return max(-1.0, (pwm - trim + dz) / max(1.0, trim - lo - dz))


def servo_pwm(x: float, n: int, p: ParamTable) -> int:
    """Normalised -1 .. 1 command to SERVOn microseconds (SERVOn_REVERSED flips)."""
    if p[f"SERVO{n}_REVERSED"]:
        x = -x
    trim, lo, hi = p[f"SERVO{n}_TRIM"], p[f"SERVO{n}_MIN"], p[f"SERVO{n}_MAX"]
    x = max(-1.0, min(1.0, x))
    return int(round(trim + x * (hi - trim) if x >= 0 else trim + x * (trim - lo)))


def skid_steer(throttle: float, steering: float) -> tuple[float, float]:
    steering = max(-1.0, min(1.0, steering))
    headroom = 1.0 - abs(steering)
    throttle = max(-headroom, min(headroom, throttle))
    return throttle + steering, throttle - steering


def mix(profile_name: str, manual: bool, armed: bool, rc: list[int | None], p: ParamTable,
        servo_set: dict[int, int]) -> list[int]:
    """SERVO1..16 outputs in microseconds (0 = no pulses)."""
    active = armed and manual
    out = [0] * MAX_SERVO_CHANNELS
    if profile_name == "rover":
        s_ch, t_ch = int(p["RCMAP_ROLL"]), int(p["RCMAP_THROTTLE"])
        steering = normalize_rc(rc[s_ch - 1], s_ch, p) if active else 0.0
        throttle = normalize_rc(rc[t_ch - 1], t_ch, p) if active else 0.0
        left, right = skid_steer(throttle, steering)
        axes = {GROUND_STEERING: steering, THROTTLE: throttle, THROTTLE_LEFT: left, THROTTLE_RIGHT: right}
    else:
        axes = {fn: (normalize_rc(rc[SUB_AXIS_CHANNEL[a] - 1], SUB_AXIS_CHANNEL[a], p) if active else 0.0)
                for fn, a in SUB_MOTOR_AXES.items()}
    for n in range(1, MAX_SERVO_CHANNELS + 1):
        fn = int(p[f"SERVO{n}_FUNCTION"])
        if fn in axes:
            out[n - 1] = servo_pwm(axes[fn], n, p)
        elif RCIN1 <= fn <= RCIN16:
            ch = fn - RCIN1 + 1
            value = rc[ch - 1] if ch <= len(rc) else None
            out[n - 1] = int(value) if (active and value is not None) else int(p[f"SERVO{n}_TRIM"])
        elif fn == 0 and n in servo_set:
            out[n - 1] = servo_set[n] if active else int(p[f"SERVO{n}_TRIM"])
        elif fn != 0:
            out[n - 1] = int(p[f"SERVO{n}_TRIM"])
    return out
