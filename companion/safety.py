"""The safety state machine: pure, time passed in.

Every tick the runtime lists the faults it sees (``assess``); the machine decides whether
to command, hold neutral, or release the overrides, and which transitions to announce (log
and STATUSTEXT).  On any fault: neutral for ``neutral_hold_s`` (the boat stops being
pushed), then release (the autopilot's own failsafes and the pilot's radio take over).
After the faults clear it resumes only as configured: ``auto`` after ``resume_holdoff_s``
of clean data, or ``hold`` (stays released until restarted by the operator).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

COMMAND, NEUTRAL, RELEASE, IDLE = "command", "neutral", "release", "idle"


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
    state: str = "standby"          # standby, active, neutral, released
    since_s: float = 0.0
    reasons: tuple[str, ...] = ()
    clear_since_s: float | None = None
    latched: bool = False


def assess(now_s: float, params: SafetyParams, heartbeat_age_s: float, attitude_age_s: float,
           position_age_s: float, needs_position: bool, armed: bool, mode_owned: bool,
           gps_fix_ok: bool = True, extra: tuple[str, ...] = (), needs_attitude: bool = True) -> tuple[str, ...]:
    faults = []
    if not heartbeat_age_s <= params.heartbeat_timeout_s:
        faults.append(f"autopilot heartbeat lost ({_age(heartbeat_age_s)})")
    if needs_attitude and not attitude_age_s <= params.attitude_max_age_s:
        faults.append(f"attitude stale ({_age(attitude_age_s)})")
    if needs_position and not position_age_s <= params.position_max_age_s:
        faults.append(f"position stale ({_age(position_age_s)})")
    if needs_position and not gps_fix_ok:
        faults.append("GPS fix lost")
    if not armed:
        faults.append("autopilot disarmed")
    elif not mode_owned:
        faults.append("autopilot mode not ours")
    return tuple(faults) + tuple(extra)


PILOT = "pilot has taken over"


def geofence_breach(north_m: float, east_m: float, radius_m: float,
                    polygon_ne: tuple[tuple[float, float], ...] = ()) -> str | None:
    """A circle about home (radius 0 = none) and/or a polygon of NED vertices."""
    if radius_m > 0 and math.hypot(north_m, east_m) > radius_m:
        return f"geofence breached ({math.hypot(north_m, east_m):.0f} m from home, limit {radius_m:g} m)"
    if len(polygon_ne) >= 3:
        inside = False
        for (n1, e1), (n2, e2) in zip(polygon_ne, polygon_ne[1:] + polygon_ne[:1]):
            if (e1 > east_m) != (e2 > east_m):
                n_cross = n1 + (east_m - e1) * (n2 - n1) / (e2 - e1)
                if north_m < n_cross:
                    inside = not inside
        if not inside:
            return "geofence breached (outside the polygon)"
    return None


def _age(age_s: float) -> str:
    return "never seen" if math.isinf(age_s) else f"{age_s:.1f} s old"


def step(s: SafetyState, now_s: float, faults: tuple[str, ...], p: SafetyParams) -> tuple[str, SafetyState, list[str]]:
    """Returns (action, new state, announcements)."""
    events: list[str] = []
    if any(f.startswith(PILOT) for f in faults) and s.state in ("active", "neutral"):
        # the pilot's radio outranks everything: no neutral hold, let go at once
        events.append("stop: " + "; ".join(faults))
        events.append("overrides released")
        return RELEASE, SafetyState("released", now_s, faults, None, p.resume == "hold"), events
    if faults:
        if s.state == "active":
            events.append("stop: " + "; ".join(faults))
            return NEUTRAL, SafetyState("neutral", now_s, faults, None, p.resume == "hold"), events
        if s.state == "neutral":
            if now_s - s.since_s >= p.neutral_hold_s:
                events.append("overrides released")
                return RELEASE, replace(s, state="released", since_s=now_s, reasons=faults, clear_since_s=None), events
            return NEUTRAL, replace(s, reasons=faults), events
        return IDLE, replace(s, reasons=faults, clear_since_s=None), events
    # no faults
    if s.state == "active":
        return COMMAND, s, events
    if s.state == "neutral":  # cleared before release: finish the stop cleanly first
        return NEUTRAL if now_s - s.since_s < p.neutral_hold_s else RELEASE, (
            s if now_s - s.since_s < p.neutral_hold_s else replace(s, state="released", since_s=now_s)), (
            [] if now_s - s.since_s < p.neutral_hold_s else ["overrides released"])
    if s.latched:
        return IDLE, s, events
    clear_since = s.clear_since_s if s.clear_since_s is not None else now_s
    holdoff = 0.0 if s.state == "standby" else p.resume_holdoff_s
    if now_s - clear_since >= holdoff:
        events.append("commanding" if s.state == "standby" else "resume: faults cleared")
        return COMMAND, SafetyState("active", now_s), events
    return IDLE, replace(s, clear_since_s=clear_since), events
