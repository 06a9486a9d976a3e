"""The safety state machine: pure, time passed in.

Every tick the runtime lists the faults it sees (``assess``); the machine decides whether
to command, hold neutral, or release the overrides, and which transitions to announce (log
and STATUSTEXT).  On any fault: neutral for ``neutral_hold_s`` (the boat stops being
pushed), then release (the autopilot's own failsafes and the pilot's radio take over).
After the faults clear it resumes only as configured: ``auto`` after ``resume_holdoff_s``
of clean data, or ``hold`` (stays released until restarted by the operator).

Faults are ``Fault``: a ``FaultCode`` the machine acts on and the words the operator reads (a
``Fault`` is its text as a string, so logs and announcements join them as before).
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

from companion.frozen import evolve
from companion.names import NamedEnum


class Action(NamedEnum):
    COMMAND = "command"
    NEUTRAL = "neutral"
    RELEASE = "release"
    IDLE = "idle"


COMMAND, NEUTRAL, RELEASE, IDLE = Action.COMMAND, Action.NEUTRAL, Action.RELEASE, Action.IDLE


class State(NamedEnum):
    STANDBY = "standby"
    ACTIVE = "active"
    NEUTRAL = "neutral"
    RELEASED = "released"


class FaultCode(enum.Enum):
    HEARTBEAT_LOST = "heartbeat lost"
    HEARTBEAT_STATE_UNKNOWN = "mode and arming unknown"
    ATTITUDE_STALE = "attitude stale"
    POSITION_STALE = "position stale"
    GPS_FIX_LOST = "GPS fix lost"
    DISARMED = "disarmed"
    MODE_NOT_OURS = "mode not ours"
    PILOT = "pilot takeover"
    GEOFENCE = "geofence"
    OVERRUN = "tick overrun"
    JOYSTICK_LOST = "joystick lost"
    DEADMAN = "dead-man released"
    RUNAWAY = "runaway"
    OTHER = "other"


class Fault(str):
    """A fault: its ``code`` (what the machine acts on) and its text (what the operator reads)."""

    code: FaultCode

    def __new__(cls, code: FaultCode, text: str) -> "Fault":
        f = super().__new__(cls, text)
        f.code = code
        return f

    @property
    def text(self) -> str:
        return str.__str__(self)

    def __repr__(self) -> str:
        return f"Fault({self.code.name}, {self.text!r})"


def code_of(fault: str) -> FaultCode:
    return fault.code if isinstance(fault, Fault) else FaultCode.OTHER


PILOT = "pilot has taken over"


def pilot_takeover(detail: str) -> Fault:
    """The pilot's radio outranks everything (a takeover switch above 1700 us)."""
    return Fault(FaultCode.PILOT, f"{PILOT} ({detail})")


@dataclass(frozen=True)
class SafetyParams:
    heartbeat_timeout_s: float = 1.5
    attitude_max_age_s: float = 0.5
    position_max_age_s: float = 1.5
    neutral_hold_s: float = 0.3
    resume: str = "auto"            # "auto" or "hold"
    resume_holdoff_s: float = 2.0

    @classmethod
    def from_limits(cls, limits, resume: str = "auto") -> "SafetyParams":
        """From a controller file's ``safety`` section (``companion.config.controller.SafetyLimits``)."""
        return cls(heartbeat_timeout_s=limits.heartbeat_timeout_s, attitude_max_age_s=limits.attitude_max_age_s,
                   position_max_age_s=limits.position_max_age_s, resume=resume,
                   resume_holdoff_s=limits.resume_holdoff_s)


@dataclass(frozen=True)
class SafetyState:
    state: State = State.STANDBY
    since_s: float = 0.0
    reasons: tuple[str, ...] = ()
    clear_since_s: float | None = None
    latched: bool = False


class Observed(NamedTuple):
    """What the runtime sees of the autopilot this tick (a named tuple: one per tick)."""
    heartbeat_age_s: float
    attitude_age_s: float
    position_age_s: float
    armed: bool
    mode_owned: bool
    gps_fix_ok: bool = True


class Needs(NamedTuple):
    """What the running control needs (MANUAL needs neither attitude nor position)."""
    position: bool
    attitude: bool = True


def assess(p: SafetyParams, seen: Observed, needs: Needs, extra: tuple[str, ...] = ()) -> tuple[str, ...]:
    faults = []
    if not seen.heartbeat_age_s <= p.heartbeat_timeout_s:
        faults.append(Fault(FaultCode.HEARTBEAT_LOST, f"autopilot heartbeat lost ({_age(seen.heartbeat_age_s)})"))
    if needs.attitude and not seen.attitude_age_s <= p.attitude_max_age_s:
        faults.append(Fault(FaultCode.ATTITUDE_STALE, f"attitude stale ({_age(seen.attitude_age_s)})"))
    if needs.position and not seen.position_age_s <= p.position_max_age_s:
        faults.append(Fault(FaultCode.POSITION_STALE, f"position stale ({_age(seen.position_age_s)})"))
    if needs.position and not seen.gps_fix_ok:
        faults.append(Fault(FaultCode.GPS_FIX_LOST, "GPS fix lost"))
    if not seen.armed:
        faults.append(Fault(FaultCode.DISARMED, "autopilot disarmed"))
    elif not seen.mode_owned:
        faults.append(Fault(FaultCode.MODE_NOT_OURS, "autopilot mode not ours"))
    return tuple(faults) + tuple(extra)


def geofence_breach(north_m: float, east_m: float, radius_m: float,
                    polygon_ne: tuple[tuple[float, float], ...] = ()) -> Fault | None:
    """A circle about home (radius 0 = none) and/or a polygon of NED vertices."""
    if radius_m > 0 and math.hypot(north_m, east_m) > radius_m:
        return Fault(FaultCode.GEOFENCE, f"geofence breached ({math.hypot(north_m, east_m):.0f} m from home, "
                                         f"limit {radius_m:g} m)")
    if len(polygon_ne) >= 3:
        inside = False
        for (n1, e1), (n2, e2) in zip(polygon_ne, polygon_ne[1:] + polygon_ne[:1]):
            if (e1 > east_m) != (e2 > east_m):
                n_cross = n1 + (east_m - e1) * (n2 - n1) / (e2 - e1)
                if north_m < n_cross:
                    inside = not inside
        if not inside:
            return Fault(FaultCode.GEOFENCE, "geofence breached (outside the polygon)")
    return None


def _age(age_s: float) -> str:
    return "never seen" if math.isinf(age_s) else f"{age_s:.1f} s old"


def step(s: SafetyState, now_s: float, faults: tuple[str, ...], p: SafetyParams) -> tuple[Action, SafetyState, list[str]]:
    """Returns (action, new state, announcements)."""
    events: list[str] = []
    if any(code_of(f) is FaultCode.PILOT for f in faults) and s.state in (State.ACTIVE, State.NEUTRAL):
        # the pilot's radio outranks everything: no neutral hold, let go at once
        events.append("stop: " + "; ".join(faults))
        events.append("overrides released")
        return RELEASE, SafetyState(State.RELEASED, now_s, faults, None, p.resume == "hold"), events
    if faults:
        if s.state == State.ACTIVE:
            events.append("stop: " + "; ".join(faults))
            return NEUTRAL, SafetyState(State.NEUTRAL, now_s, faults, None, p.resume == "hold"), events
        if s.state == State.NEUTRAL:
            if now_s - s.since_s >= p.neutral_hold_s:
                events.append("overrides released")
                return RELEASE, evolve(s, state=State.RELEASED, since_s=now_s, reasons=faults,
                                        clear_since_s=None), events
            return NEUTRAL, evolve(s, reasons=faults), events
        return IDLE, evolve(s, reasons=faults, clear_since_s=None), events
    # no faults
    if s.state == State.ACTIVE:
        return COMMAND, s, events
    if s.state == State.NEUTRAL:  # cleared before release: finish the stop cleanly first
        return NEUTRAL if now_s - s.since_s < p.neutral_hold_s else RELEASE, (
            s if now_s - s.since_s < p.neutral_hold_s else evolve(s, state=State.RELEASED, since_s=now_s)), (
            [] if now_s - s.since_s < p.neutral_hold_s else ["overrides released"])
    if s.latched:
        return IDLE, s, events
    clear_since = s.clear_since_s if s.clear_since_s is not None else now_s
    holdoff = 0.0 if s.state == State.STANDBY else p.resume_holdoff_s
    if now_s - clear_since >= holdoff:
        events.append("commanding" if s.state == State.STANDBY else "resume: faults cleared")
        return COMMAND, SafetyState(State.ACTIVE, now_s), events
    return IDLE, evolve(s, clear_since_s=clear_since), events
