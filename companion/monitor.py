"""Watching the control itself: runaways and a sea the boat cannot hold.  Pure, time passed in.

The safety machine (``companion.safety``) watches the data and the autopilot; this watches
what the loops make of them, because a loop fed a wrong model (an identified E too small, a
sign error in a vehicle file) or beaten by the sea fails without any data going stale:

spinning      the yaw rate, low-passed over 1 s (so waves, which swing it both ways, do not
              count), above the limit for more than ``spin_time_s``: a fault.
overspeed     the surge speed, low-passed over 2 s, above the set-point by the margin (and by
              half the set-point) for more than ``overspeed_time_s`` without slowing down: a
              fault.  A boat coasting down to a lower set-point (a lagged drive takes many
              seconds) keeps losing speed and is not a runaway; a runaway does not slow.  A
              lower set-point counts as coming down over 10 s.
cannot hold   the position error (station keeping) or the heading error above its threshold,
              still growing after ``cannot_hold_s`` while the allocator reports the actuators
              limited: a warning, then what the controller file says (``on_cannot_hold``):
              ``warn`` only, ``into_wind`` (station keeping: point the bow at the hold point,
              i.e. into the weather that pushed the boat off it), or ``stop`` (a fault).

Faults stop commanding (neutral, then release, as every fault) and end the run non-zero.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple

from companion.frames import wrap_pi

YAW_FILTER_S, SURGE_FILTER_S = 1.0, 2.0
SLOWING_M_S = 0.05   # an overspeed whose low-passed speed has fallen this much starts its time again
# after a lower set-point the overspeed is judged against one that comes down over this (the
# mu_asv's drive lags 13.6 s): a boat still at the speed it was asked for a moment ago is no runaway
SETPOINT_DECAY_S = 10.0


class OnCannotHold(str, Enum):
    WARN = "warn"
    INTO_WIND = "into_wind"
    STOP = "stop"


@dataclass(frozen=True)
class MonitorParams:
    spin_yaw_rate_rad_s: float = math.radians(60.0)
    spin_time_s: float = 1.0
    overspeed_margin_m_s: float = 0.5
    overspeed_time_s: float = 2.0
    cannot_hold_m: float = 5.0
    cannot_hold_heading_rad: float = math.radians(20.0)
    cannot_hold_s: float = 5.0
    on_cannot_hold: OnCannotHold = OnCannotHold.STOP

    @classmethod
    def from_controller(cls, cfg) -> "MonitorParams":
        s = cfg.safety
        spin = s.spin_yaw_rate_deg_s or min(180.0, 3.0 * cfg.heading.max_yaw_rate_deg_s)
        return cls(math.radians(spin), s.spin_time_s, s.overspeed_margin_m_s, s.overspeed_time_s, s.cannot_hold_m,
                   math.radians(s.cannot_hold_heading_deg), s.cannot_hold_s, OnCannotHold(s.on_cannot_hold))


class MonitorState(NamedTuple):   # one per tick: a named tuple, built whole by ``watch``
    last_s: float | None = None
    yaw_rate_lp: float = 0.0
    surge_lp: float | None = None
    spin_since_s: float | None = None
    overspeed_since_s: float | None = None
    overspeed_from: float = 0.0        # the low-passed speed when the overspeed time (re)started
    surge_reference: float | None = None   # the set-point, followed up at once and down over SETPOINT_DECAY_S
    grow_since_s: float | None = None
    grow_from: float = 0.0             # the error when it started growing under saturation
    cannot_hold: bool = False          # announced (re-armed once the error is back under threshold)


class Verdict(NamedTuple):   # one per tick: a named tuple, not a frozen dataclass
    faults: tuple[str, ...] = ()
    warning: str | None = None         # announce once, as a STATUSTEXT WARNING
    heading_override_rad: float | None = None   # into_wind: the station-keeping heading to hold


CALM = Verdict()   # nothing to report: most ticks' verdict


def _lp(prev: float, x: float, dt: float, tc: float) -> float:
    return prev + (x - prev) * (dt / (tc + dt))


def watch(s: MonitorState, p: MonitorParams, now_s: float, yaw_rate_rad_s: float, surge_m_s: float,
          surge_setpoint_m_s: float | None, error: tuple[str, float] | None, limited: bool,
          bearing_to_hold_rad: float | None = None) -> tuple[MonitorState, Verdict]:
    """``error``: ("position", metres from the hold point) or ("heading", rad), or None when the
    set-point has neither; ``limited``: the allocator reported a limit on the last tick."""
    dt = 0.0 if s.last_s is None else max(0.0, now_s - s.last_s)
    r_lp = _lp(s.yaw_rate_lp, yaw_rate_rad_s, dt, YAW_FILTER_S)
    u_lp = surge_m_s if s.surge_lp is None else _lp(s.surge_lp, surge_m_s, dt, SURGE_FILTER_S)
    faults = []
    spin_since = (s.spin_since_s if s.spin_since_s is not None else now_s) if abs(r_lp) > p.spin_yaw_rate_rad_s \
        else None
    if spin_since is not None and now_s - spin_since > p.spin_time_s:
        faults.append(f"spinning: yaw rate {math.degrees(r_lp):+.0f} deg/s for {now_s - spin_since:.1f} s "
                      f"(limit {math.degrees(p.spin_yaw_rate_rad_s):.0f})")
    ref = None
    if surge_setpoint_m_s is not None:
        prev = s.surge_reference
        ref = surge_setpoint_m_s if prev is None or surge_setpoint_m_s >= prev else \
            _lp(prev, surge_setpoint_m_s, dt, SETPOINT_DECAY_S)
    over = ref is not None and u_lp > ref + max(p.overspeed_margin_m_s, 0.5 * abs(ref))
    over_since, over_from = None, 0.0
    if over:
        if s.overspeed_since_s is None or u_lp < s.overspeed_from - SLOWING_M_S:
            over_since, over_from = now_s, u_lp      # (re)start: slowing down, it is coasting
        else:
            over_since, over_from = s.overspeed_since_s, s.overspeed_from
    if over_since is not None and now_s - over_since > p.overspeed_time_s:
        faults.append(f"overspeed: {u_lp:.1f} m/s for {now_s - over_since:.1f} s against a set-point of "
                      f"{surge_setpoint_m_s:.1f} m/s")
    grow_since, grow_from, announced = None, 0.0, s.cannot_hold
    warning, override = None, None
    if error is not None:
        kind, e = error
        threshold = p.cannot_hold_m if kind == "position" else p.cannot_hold_heading_rad
        if e <= threshold:
            announced = False
        elif limited:
            if s.grow_since_s is None or e < s.grow_from:
                grow_since, grow_from = now_s, e      # (re)start: it must keep growing from here
            else:
                grow_since, grow_from = s.grow_since_s, s.grow_from
        if grow_since is not None and now_s - grow_since >= p.cannot_hold_s and e > grow_from and not announced:
            unit = f"{e:.1f} m off the point" if kind == "position" else f"{math.degrees(e):.0f} deg off"
            warning = f"cannot hold: {unit} with the actuators at their limit"
            announced = True
            if p.on_cannot_hold is OnCannotHold.STOP:
                faults.append(warning)
        if announced and p.on_cannot_hold is OnCannotHold.INTO_WIND and kind == "position" \
                and bearing_to_hold_rad is not None:
            override = wrap_pi(bearing_to_hold_rad)
    new = MonitorState(last_s=now_s, yaw_rate_lp=r_lp, surge_lp=u_lp, spin_since_s=spin_since,
                       overspeed_since_s=over_since, overspeed_from=over_from, surge_reference=ref,
                       grow_since_s=grow_since, grow_from=grow_from, cannot_hold=announced)
    return new, (Verdict(tuple(faults), warning, override) if faults or warning is not None or override is not None
                 else CALM)


def errors(nav, sp) -> tuple[tuple[str, float] | None, float | None]:
    """From the navigation estimate and the set-point: the error to watch and the bearing from
    the boat to the hold point (station keeping), or the heading error."""
    if sp is None:
        return None, None
    if sp.hold_north_m is not None:
        dn, de = sp.hold_north_m - nav.north_m, sp.hold_east_m - nav.east_m
        return ("position", math.hypot(dn, de)), math.atan2(de, dn)
    if sp.heading_rad is not None:
        return ("heading", abs(wrap_pi(sp.heading_rad - nav.heading_rad))), None
    return None, None
