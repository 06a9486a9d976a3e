"""Output backends: actuator PWMs to the MAVLink messages that make ArduPilot drive them.

Actuator i of the vehicle file drives ``channels[i]``, the SERVOn found at connect by its
servo function (``companion.firmware.bind_outputs``, never by position); each backend checks
the autopilot's SERVOn_FUNCTION (and RC calibration) there so what it sends lands where it
should, and refuses with the reason otherwise.
  rc-override      Rover sticks (ch1 steering, ch3 throttle; RCIN passthrough channels for
                   the rest) or ArduSub sticks (ch5 forward, ch2 roll, ...), inverting
                   ArduPilot's RC normalisation (trim, dead zone, min/max) and skid mixing.
  rc-passthrough   one RC channel per thruster (SERVOn_FUNCTION = 51..66, RCIN1..16).
  servo            MAV_CMD_DO_SET_SERVO on outputs whose function is 0 (unassigned).
  manual-control   MANUAL_CONTROL (Rover: y steering, z throttle, -1000..1000).
Release: channels 1-8 with 0, 9-18 with 65534; servos back to trim.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion.runtime.framing import FastPack

GROUND_STEERING, THROTTLE, THROTTLE_LEFT, THROTTLE_RIGHT = 26, 70, 73, 74
RCIN1, RCIN16 = 51, 66
SUB_MOTOR_CHANNEL = {33: 5, 34: 2, 35: 4, 36: 6, 37: 3, 38: 1}  # this project's ArduSub 2-DOF frame
NO_CHANGE, RELEASE_LOW, RELEASE_HIGH = 65535, 0, 65534


class OutputConfigError(RuntimeError):
    pass


@dataclass
class AutopilotParams:
    values: dict[str, float]

    def get(self, name: str, default: float | None = None) -> float:
        if name in self.values:
            return self.values[name]
        if default is None:
            raise OutputConfigError(f"the autopilot did not report parameter {name}")
        return default


def stick_params(ch: int, p: AutopilotParams) -> tuple[float, float, float, float]:
    """RCn_TRIM, _MIN, _MAX, _DZ (ArduPilot's defaults where the autopilot did not say)."""
    return p.get(f"RC{ch}_TRIM", 1500), p.get(f"RC{ch}_MIN", 1100), p.get(f"RC{ch}_MAX", 1900), p.get(f"RC{ch}_DZ", 0)


def servo_params(n: int, p: AutopilotParams) -> tuple[float, float, float, float]:
    """SERVOn_TRIM, _MIN, _MAX, _REVERSED."""
    return (p.get(f"SERVO{n}_TRIM", 1500), p.get(f"SERVO{n}_MIN", 1100), p.get(f"SERVO{n}_MAX", 1900),
            p.get(f"SERVO{n}_REVERSED", 0))


def stick_pwm(normalised: float, ch: int, p: AutopilotParams, rc: tuple | None = None) -> int:
    """Inverse of ArduPilot's RC normalisation: the RC PWM that reads as this -1..1 stick.
    ``rc``: the channel's ``stick_params``, when the caller keeps them."""
    x = max(-1.0, min(1.0, normalised))
    trim, lo, hi, dz = rc if rc is not None else stick_params(ch, p)
    if abs(x) < 1e-6:
        return int(trim)
    if x > 0:
        return int(round(trim + dz + x * (hi - trim - dz)))
    return int(round(trim - dz + x * (trim - lo - dz)))


def servo_normalised(pwm: float, n: int, p: AutopilotParams, servo: tuple | None = None) -> float:
    trim, lo, hi, reversed_ = servo if servo is not None else servo_params(n, p)
    x = (pwm - trim) / (hi - trim) if pwm >= trim else (pwm - trim) / (trim - lo)
    return -x if reversed_ else x


CHANNEL_FIELDS = {ch: f"chan{ch}_raw" for ch in range(1, 19)}


class RcOverrideMessage(FastPack, mavlink2.MAVLink_rc_channels_override_message):
    """RC_CHANNELS_OVERRIDE, 50-100 a second: packed by ``framing.FastPack`` (pymavlink's bytes
    from a prebuilt struct and the C checksum; signed links through pymavlink)."""


class Backend:
    name = ""

    def __init__(self, channels: tuple[int, ...], params: AutopilotParams, frame: str):
        self.channels, self.p, self.frame = tuple(channels), params, frame
        self.n = len(self.channels)
        self.functions = [int(params.get(f"SERVO{n}_FUNCTION")) for n in self.channels]
        self.touched: set[int] = set()
        # the autopilot's calibration, read once: the parameters do not change after connect
        self._servo = [servo_params(n, params) for n in self.channels]
        self._rc: dict[int, tuple] = {}

    def _stick(self, normalised: float, ch: int) -> int:
        rc = self._rc.get(ch)
        if rc is None:
            rc = self._rc[ch] = stick_params(ch, self.p)
        return stick_pwm(normalised, ch, self.p, rc)

    def messages(self, mav, target: int, pwm: tuple[float, ...]) -> Sequence:
        """This tick's command messages, to send at once: a backend may refill the same message
        object on the next tick (``RcChannelsBackend``), so a caller must not keep them."""
        raise NotImplementedError

    def release(self, mav, target: int) -> list:
        return []


class RcChannelsBackend(Backend):
    """Shared by rc-override and rc-passthrough: build the 18 channel values, then release them.

    The command is one RC_CHANNELS_OVERRIDE per backend, refilled on every tick: the channels
    a backend drives follow from the servo functions alone, so each tick writes the same two to
    six fields and the others stay as built (1-8 "no change", 9-18 0: ignored), instead of a new
    pymavlink message of 20 fields 50-100 times a second."""

    def __init__(self, channels, params, frame):
        super().__init__(channels, params, frame)
        self._command = _override(1, [NO_CHANGE] * 8 + [0] * 10)
        self._driven: frozenset[int] = frozenset()

    def _channels(self, pwm) -> dict[int, int]:
        raise NotImplementedError

    def messages(self, mav, target, pwm):
        msg, out = self._command, self._channels(pwm)
        if out.keys() != self._driven:   # first tick (or, never seen, a backend that drives others now)
            for ch in self._driven - out.keys():
                setattr(msg, CHANNEL_FIELDS[ch], NO_CHANGE if ch <= 8 else 0)
            self._driven = frozenset(out)
            self.touched.update(out)
        msg.target_system = target
        for ch, v in out.items():
            setattr(msg, CHANNEL_FIELDS[ch], int(v))
        return (msg,)

    def release(self, mav, target):
        values = [NO_CHANGE] * 8 + [0] * 10
        for ch in self.touched:
            values[ch - 1] = RELEASE_LOW if ch <= 8 else RELEASE_HIGH
        return [_override(target, values)] if self.touched else []


def _override(target: int, values: list[int]) -> RcOverrideMessage:
    return RcOverrideMessage(target, 1, *values)


class RcOverrideBackend(RcChannelsBackend):
    name = "rc-override"

    def __init__(self, n, params, frame):
        super().__init__(n, params, frame)
        if frame == "sub":
            bad = [n for n, f in zip(self.channels, self.functions) if f not in SUB_MOTOR_CHANNEL]
        else:
            ok = {GROUND_STEERING, THROTTLE, THROTTLE_LEFT, THROTTLE_RIGHT} | set(range(RCIN1, RCIN16 + 1))
            bad = [n for n, f in zip(self.channels, self.functions) if f not in ok]
            if (THROTTLE_LEFT in self.functions) != (THROTTLE_RIGHT in self.functions):
                raise OutputConfigError("skid steering needs both SERVOn_FUNCTION 73 and 74")
        if bad:
            raise OutputConfigError(f"rc-override cannot reach SERVO{bad} (function "
                                    f"{[self.functions[self.channels.index(b)] for b in bad]}); "
                                    "use rc-passthrough or servo")
        self.steer_ch, self.thr_ch = int(params.get("RCMAP_ROLL", 1)), int(params.get("RCMAP_THROTTLE", 3))
        # (actuator, RC channel) of the RCIN passthrough outputs
        self._rcin = tuple((i, f - RCIN1 + 1) for i, f in enumerate(self.functions) if RCIN1 <= f <= RCIN16)

    def _channels(self, pwm):
        out: dict[int, int] = {}
        norm = {f: servo_normalised(p, n, self.p, sv) for p, n, f, sv in zip(pwm, self.channels, self.functions,
                                                                             self._servo)}
        if self.frame == "sub":
            for f, ch in SUB_MOTOR_CHANNEL.items():
                if f in norm:
                    out[ch] = self._stick(norm[f], ch)
            return out
        if THROTTLE_LEFT in norm:  # skid steering: left = thr + str, right = thr - str
            thr = 0.5 * (norm[THROTTLE_LEFT] + norm[THROTTLE_RIGHT])
            steer = 0.5 * (norm[THROTTLE_LEFT] - norm[THROTTLE_RIGHT])
            out[self.thr_ch], out[self.steer_ch] = self._stick(thr, self.thr_ch), self._stick(steer, self.steer_ch)
        if THROTTLE in norm:
            out[self.thr_ch] = self._stick(norm[THROTTLE], self.thr_ch)
        if GROUND_STEERING in norm:
            out[self.steer_ch] = self._stick(norm[GROUND_STEERING], self.steer_ch)
        for i, ch in self._rcin:
            out[ch] = int(round(pwm[i]))
        return out


class RcPassthroughBackend(RcChannelsBackend):
    name = "rc-passthrough"

    def __init__(self, n, params, frame):
        super().__init__(n, params, frame)
        bad = [n for n, f in zip(self.channels, self.functions) if not RCIN1 <= f <= RCIN16]
        if bad:
            raise OutputConfigError(f"rc-passthrough needs SERVOn_FUNCTION 51..66 (RCIN1..16) on SERVO{bad}")

    def _channels(self, pwm):
        return {f - RCIN1 + 1: int(round(pwm[i])) for i, f in enumerate(self.functions)}


class ServoBackend(Backend):
    name = "servo"

    def __init__(self, n, params, frame):
        super().__init__(n, params, frame)
        bad = [n for n, f in zip(self.channels, self.functions) if f != 0]
        if bad:
            raise OutputConfigError(f"servo output needs SERVOn_FUNCTION 0 (unassigned) on SERVO{bad}; "
                                    "ArduPilot refuses DO_SET_SERVO on assigned outputs")

    def messages(self, mav, target, pwm):
        self.touched.update(self.channels)
        return [mav.command_long_encode(target, 1, mavutil.mavlink.MAV_CMD_DO_SET_SERVO, 0, n,
                                        int(round(pwm[i])), 0, 0, 0, 0, 0) for i, n in enumerate(self.channels)]

    def release(self, mav, target):
        return [mav.command_long_encode(target, 1, mavutil.mavlink.MAV_CMD_DO_SET_SERVO, 0, n,
                                        int(self.p.get(f"SERVO{n}_TRIM", 1500)), 0, 0, 0, 0, 0)
                for n in sorted(self.touched)]


class ManualControlBackend(RcOverrideBackend):
    name = "manual-control"

    def messages(self, mav, target, pwm):
        ch = self._channels(pwm)
        if self.frame == "sub":
            def axis(c):
                return int(max(-1000, min(1000, (ch.get(c, 1500) - 1500) * 2)))
            z = int(max(0, min(1000, ch.get(3, 1500) - 1000)))
            return [mav.manual_control_encode(target, axis(5), axis(6), z, axis(4), 0)]
        y = int(max(-1000, min(1000, (ch.get(self.steer_ch, 1500) - 1500) * 2)))
        z = int(max(-1000, min(1000, (ch.get(self.thr_ch, 1500) - 1500) * 2)))
        return [mav.manual_control_encode(target, 0, y, z, 0, 0)]

    def release(self, mav, target):
        return [mav.manual_control_encode(target, 0, 0, 500 if self.frame == "sub" else 0, 0, 0)]


BACKENDS = {b.name: b for b in (RcOverrideBackend, RcPassthroughBackend, ServoBackend, ManualControlBackend)}
