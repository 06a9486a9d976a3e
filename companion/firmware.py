"""What differs between ArduPilot firmwares and set-ups, as pure decisions (no I/O, no clock).

- which parameter holds the ground station's sysid (``MAV_GCS_SYSID`` on master / 4.7,
  ``SYSID_MYGCS`` up to 4.6);
- which SERVOn output each actuator of the vehicle file drives, found by its ArduPilot
  servo *function* (never by its position in the file), and the exact parameter to set when
  the autopilot's set-up does not match the file;
- the ATTITUDE rates to try when the autopilot denies a SET_MESSAGE_INTERVAL (ArduPilot
  refuses intervals shorter than 1.25 main-loop periods: Rover's 50 Hz loop serves 40 Hz);
- whether the EKF uses GPS yet (real Rover's position is junk and GUIDED is refused for
  ~20-40 s after boot).
"""
from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Mapping, Sequence

# ----- the ground station's sysid --------------------------------------------------------------
GCS_SYSID_PARAMS = ("MAV_GCS_SYSID", "SYSID_MYGCS")  # newest name first


@dataclass(frozen=True)
class GcsSysid:
    param: str   # the name this autopilot has
    value: int


def resolve_gcs_sysid(values: Mapping[str, float]) -> GcsSysid | None:
    """The GCS sysid parameter the autopilot reported, whichever of the two names it has."""
    for name in GCS_SYSID_PARAMS:
        if name in values:
            return GcsSysid(name, int(values[name]))
    return None


def missing_params_message(missing: Sequence[str], answered_any: bool, requests_each: int) -> str:
    """ArduPilot does not answer PARAM_REQUEST_READ for a name it does not have, so silence
    means "no such parameter" when other reads were answered, and "no answer" only otherwise."""
    names = ", ".join(missing[:8]) + (" ..." if len(missing) > 8 else "")
    if answered_any:
        return (f"the autopilot has no parameter {names} (asked {requests_each} times; it answered for the "
                f"others): this firmware or frame does not provide it")
    return f"the autopilot did not answer any parameter request (asked for {names})"


# ----- servo functions ---------------------------------------------------------------------------
class ServoFunction(enum.IntEnum):
    DISABLED = 0
    GROUND_STEERING = 26
    MOTOR1 = 33
    MOTOR8 = 40
    RCIN1 = 51
    RCIN16 = 66
    THROTTLE = 70
    THROTTLE_LEFT = 73
    THROTTLE_RIGHT = 74
    MOTOR9 = 82
    MOTOR12 = 85
    SCRIPTING1 = 94
    SCRIPTING16 = 109


def function_name(fn: int) -> str:
    if fn == 0:
        return "Disabled"
    if fn == ServoFunction.GROUND_STEERING:
        return "GroundSteering"
    if fn == ServoFunction.THROTTLE:
        return "Throttle"
    if fn == ServoFunction.THROTTLE_LEFT:
        return "ThrottleLeft"
    if fn == ServoFunction.THROTTLE_RIGHT:
        return "ThrottleRight"
    if ServoFunction.MOTOR1 <= fn <= ServoFunction.MOTOR8:
        return f"Motor{fn - ServoFunction.MOTOR1 + 1}"
    if ServoFunction.MOTOR9 <= fn <= ServoFunction.MOTOR12:
        return f"Motor{fn - ServoFunction.MOTOR9 + 9}"
    if ServoFunction.RCIN1 <= fn <= ServoFunction.RCIN16:
        return f"RCIN{fn - ServoFunction.RCIN1 + 1}"
    if ServoFunction.SCRIPTING1 <= fn <= ServoFunction.SCRIPTING16:
        return f"Script{fn - ServoFunction.SCRIPTING1 + 1}"
    return f"function {fn}"


def is_rcin(fn: int) -> bool:
    return ServoFunction.RCIN1 <= fn <= ServoFunction.RCIN16


# Rover's own default wiring (its SERVOn_FUNCTION defaults): where a missing function is
# most likely meant to go, so the suggested fix names that output.
ROVER_DEFAULT_CHANNEL = {ServoFunction.GROUND_STEERING: 1, ServoFunction.THROTTLE: 3,
                         ServoFunction.THROTTLE_LEFT: 1, ServoFunction.THROTTLE_RIGHT: 3}
DRIVE_FUNCTIONS = frozenset({ServoFunction.GROUND_STEERING, ServoFunction.THROTTLE, ServoFunction.THROTTLE_LEFT,
                             ServoFunction.THROTTLE_RIGHT})
SERVO_CHANNELS_READ = 16  # SERVO1..16: every output of the common boards and of the SITL


class OutputPath(enum.Enum):
    RC_OVERRIDE = "rc-override"
    RC_PASSTHROUGH = "rc-passthrough"
    SERVO = "servo"
    MANUAL_CONTROL = "manual-control"


@dataclass(frozen=True)
class ActuatorSpec:
    name: str
    servo_function: int
    servo_channel: int = 0   # only for --output servo (function 0 cannot identify an output)


@dataclass(frozen=True)
class OutputBinding:
    channels: tuple[int, ...]     # SERVOn driven by actuator i
    functions: tuple[int, ...]    # the autopilot's SERVOn_FUNCTION there

    def describe(self, names: Sequence[str]) -> str:
        return ", ".join(f"{n} -> SERVO{c} ({function_name(f)})" for n, c, f in zip(names, self.channels, self.functions))


@dataclass(frozen=True)
class BindResult:
    binding: OutputBinding | None
    problems: tuple[str, ...]


def bind_outputs(actuators: Sequence[ActuatorSpec], servo_functions: Mapping[int, int],
                 path: OutputPath) -> BindResult:
    """Each actuator to the SERVOn whose SERVOn_FUNCTION is the file's function (the k-th
    actuator of a function to its k-th output); problems name the exact parameter to set."""
    problems: list[str] = []
    channels: list[int] = []
    taken: set[int] = set()
    suggested: set[int] = set()

    needed = {a.servo_function for a in actuators}

    def free_channel(preferred: int) -> int | None:
        """The output to propose: the preferred one when it is unassigned or drives the boat in a
        way this file does not use (a skid-steer file on a rudder boat's SERVO1/3), else the
        first unassigned one."""
        cur = servo_functions.get(preferred, 0)
        if preferred and preferred not in suggested | taken and (
                cur == 0 or (cur in DRIVE_FUNCTIONS and cur not in needed)):
            return preferred
        for n in sorted(servo_functions):
            if servo_functions[n] == 0 and n not in suggested | taken:
                return n
        return None

    for a in actuators:
        fn = a.servo_function
        if path is OutputPath.SERVO:
            n = a.servo_channel
            if n <= 0:
                problems.append(f"--output servo drives outputs by number: give the vehicle file's {a.name} a "
                                f"servo_channel (its SERVOn)")
            elif servo_functions.get(n, 0) != 0:
                cur = servo_functions[n]
                problems.append(f"SERVO{n}_FUNCTION is {cur} ({function_name(cur)}): ArduPilot refuses DO_SET_SERVO "
                                f"on an assigned output; for the vehicle file's {a.name}: param set SERVO{n}_FUNCTION 0")
            channels.append(n)
            taken.add(n)
            continue
        if fn == 0:
            problems.append(f"the vehicle file's {a.name} has no servo_function: name its ArduPilot output function "
                            f"(26 GroundSteering, 70 Throttle, 73/74 ThrottleLeft/Right, 33.. Motor1.., 51-66 RCIN1-16)")
            channels.append(0)
            continue
        if path is OutputPath.RC_PASSTHROUGH and not is_rcin(fn):
            problems.append(f"rc-passthrough drives RCIN passthrough outputs, but the vehicle file's {a.name} is "
                            f"{fn} ({function_name(fn)}): use servo_function 51..66 (RCIN1..16) in the file and on "
                            f"the autopilot, or --output rc-override")
            channels.append(0)
            continue
        found = [n for n in sorted(servo_functions) if servo_functions[n] == fn and n not in taken]
        if found:
            channels.append(found[0])
            taken.add(found[0])
            continue
        n = free_channel(a.servo_channel or ROVER_DEFAULT_CHANNEL.get(fn, 0))
        channels.append(0)
        if n is None:
            problems.append(f"no output has SERVOn_FUNCTION {fn} ({function_name(fn)}) for the vehicle file's "
                            f"{a.name}, and none is free: set it on the output it is wired to")
        else:
            suggested.add(n)
            cur = servo_functions.get(n, 0)
            now = f"{cur}" if cur == 0 else f"{cur} ({function_name(cur)})"
            problems.append(f"SERVO{n}_FUNCTION is {now}, the vehicle file's {a.name} needs {fn} "
                            f"({function_name(fn)}): param set SERVO{n}_FUNCTION {fn}")
    if problems:
        return BindResult(None, tuple(problems))
    return BindResult(OutputBinding(tuple(channels), tuple(servo_functions.get(n, 0) for n in channels)), ())


# ----- stream rates ------------------------------------------------------------------------------
RATE_LADDER_HZ = (200.0, 100.0, 50.0, 40.0, 25.0, 20.0, 10.0)  # divisors of common loop rates
MIN_LOOP_HZ = 10.0


def rate_candidates_hz(wanted_hz: float) -> tuple[float, ...]:
    """The rate wanted, then the slower rungs of the ladder, fastest first (50 -> 40 -> 25 ...)."""
    return (wanted_hz,) + tuple(r for r in RATE_LADDER_HZ if r < wanted_hz - 1e-9 and r >= MIN_LOOP_HZ)


class RateOutcome(enum.Enum):
    AS_WANTED = "as wanted"
    FOLLOWED = "loop follows the served attitude rate"
    REFUSED = "refused"


@dataclass(frozen=True)
class RateDecision:
    outcome: RateOutcome
    loop_hz: float
    message: str


def decide_loop_rate(wanted_hz: float, accepted_hz: float | None, explicit: bool) -> RateDecision:
    """The control loop runs on attitude: at most as fast as the autopilot serves it.
    An explicit ``--rate`` is the user's promise, so it is refused rather than changed."""
    if accepted_hz is not None and accepted_hz >= wanted_hz - 1e-9:
        return RateDecision(RateOutcome.AS_WANTED, wanted_hz, f"ATTITUDE at {wanted_hz:g} Hz accepted")
    fix = ("set SCHED_LOOP_RATE to at least {:g} on the autopilot (it serves at most 0.8 x its loop rate)"
           .format(1.25 * wanted_hz))
    if accepted_hz is None or accepted_hz < MIN_LOOP_HZ:
        return RateDecision(RateOutcome.REFUSED, 0.0,
                            f"the autopilot accepted no ATTITUDE rate of {MIN_LOOP_HZ:g} Hz or more: {fix}")
    if explicit:
        return RateDecision(RateOutcome.REFUSED, 0.0,
                            f"the autopilot denied ATTITUDE at --rate {wanted_hz:g} Hz (fastest accepted "
                            f"{accepted_hz:g} Hz): run with --rate {accepted_hz:g} or {fix}")
    return RateDecision(RateOutcome.FOLLOWED, accepted_hz,
                        f"ATTITUDE at {wanted_hz:g} Hz denied, {accepted_hz:g} Hz accepted: the control loop runs "
                        f"at {accepted_hz:g} Hz ({fix} for {wanted_hz:g} Hz)")


SERVED_FRACTION = 0.7  # below this share of the loop rate, what arrives is not what was accepted


def decide_served_rate(loop_hz: float, served_hz: float, explicit: bool) -> RateDecision:
    """Accepted is not served: a slow radio (SERIALn_BAUD) or a busy autopilot can deliver less.
    Then the loop runs at the fastest ladder rate that does arrive, or an explicit ``--rate``
    is refused, since a loop faster than its attitude only repeats stale samples."""
    if served_hz >= SERVED_FRACTION * loop_hz:
        return RateDecision(RateOutcome.AS_WANTED, loop_hz, f"ATTITUDE served at {served_hz:.1f} Hz")
    rung = max((r for r in RATE_LADDER_HZ if r <= 1.1 * served_hz), default=0.0)
    why = (f"ATTITUDE accepted at {loop_hz:g} Hz but served at {served_hz:.1f} Hz (the link's baud rate, "
           f"SERIALn_BAUD, or other streams may be too much for it)")
    if rung < MIN_LOOP_HZ:
        return RateDecision(RateOutcome.REFUSED, 0.0, f"{why}: fewer than {MIN_LOOP_HZ:g} Hz to control on")
    if explicit:
        return RateDecision(RateOutcome.REFUSED, 0.0, f"{why}: run with --rate {rung:g}")
    return RateDecision(RateOutcome.FOLLOWED, rung, f"{why}: the control loop runs at {rung:g} Hz")


# ----- EKF and GPS -------------------------------------------------------------------------------
class EkfFlags(enum.IntFlag):
    """EKF_STATUS_REPORT.flags (MAVLink ESTIMATOR_STATUS_FLAGS)."""
    ATTITUDE = 1
    VELOCITY_HORIZ = 2
    VELOCITY_VERT = 4
    POS_HORIZ_REL = 8
    POS_HORIZ_ABS = 16
    POS_VERT_ABS = 32
    POS_VERT_AGL = 64
    CONST_POS_MODE = 128
    PRED_POS_HORIZ_REL = 256
    PRED_POS_HORIZ_ABS = 512
    UNINITIALIZED = 1024
    GPS_GLITCH = 32768


MAV_SYS_STATUS_PREARM_CHECK = 0x10000000


def ekf_uses_gps(flags: int) -> bool:
    """Absolute horizontal position and velocity, not the constant-position mode it sits in
    before GPS is fused (real Rover: 0xa7 at boot, 0x33f once "EKF3 IMU0 is using GPS")."""
    f = EkfFlags(flags & 0xFFFF)
    need = EkfFlags.ATTITUDE | EkfFlags.VELOCITY_HORIZ | EkfFlags.POS_HORIZ_ABS
    return (f & need) == need and not f & (EkfFlags.CONST_POS_MODE | EkfFlags.UNINITIALIZED | EkfFlags.GPS_GLITCH)


@dataclass(frozen=True)
class NavReadiness:
    ekf_flags: int | None        # None: the autopilot sends no EKF_STATUS_REPORT
    gps_fix_type: int | None
    prearm_ok: bool | None       # SYS_STATUS health bit PREARM_CHECK; None: not reported


def not_ready_reasons(r: NavReadiness) -> tuple[str, ...]:
    """Why a mission must not start yet; empty when it may."""
    reasons = []
    if r.gps_fix_type is None or r.gps_fix_type < 3:
        reasons.append(f"GPS fix {r.gps_fix_type if r.gps_fix_type is not None else 'unknown'} (needs 3D, 3)")
    if r.ekf_flags is not None and not ekf_uses_gps(r.ekf_flags):
        reasons.append(f"EKF not using GPS (EKF_STATUS_REPORT flags 0x{r.ekf_flags:x})")
    if r.prearm_ok is False:
        reasons.append("the autopilot's pre-arm checks fail (see its STATUSTEXT)")
    return tuple(reasons)
