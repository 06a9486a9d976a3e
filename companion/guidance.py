"""Guidance: mission step sequencing and line-of-sight waypoint following.  Pure; time passed in."""
from __future__ import annotations

import math
from dataclasses import dataclass

from companion.config.controller import Guidance
from companion.config.mission import Mission, MissionStep
from companion.estimation import NavEstimate, lat_lon_to_ned
from companion.frozen import evolve


@dataclass(frozen=True)
class Setpoint:
    step_index: int = -1
    step_name: str = ""
    neutral: bool = True
    surge_m_s: float | None = None
    heading_rad: float | None = None
    roll_rate_rad_s: float | None = None
    hold_north_m: float | None = None
    hold_east_m: float | None = None
    cross_track_m: float | None = None
    heading_rate_rad_s: float = 0.0     # how fast heading_rad turns (a weathervane's): the heading loop's feed-forward


@dataclass(frozen=True)
class MissionProgress:
    step_index: int = 0
    step_start_s: float | None = None
    hold_ned: tuple[float, float] | None = None
    heading_rad: float | None = None
    brake_from_m_s: float | None = None    # braking before a hold: the surge it began at (None: not braking)
    waypoint_index: int = 0
    leg_start_ned: tuple[float, float] | None = None
    done: bool = False


def line_of_sight(n: float, e: float, start: tuple[float, float], target: tuple[float, float],
                  lookahead_m: float) -> tuple[float, float]:
    """Heading towards the lookahead point on the leg (Fossen's LOS); returns (heading, cross-track error)."""
    path = math.atan2(target[1] - start[1], target[0] - start[0])
    cross = -(n - start[0]) * math.sin(path) + (e - start[1]) * math.cos(path)
    return path - math.atan2(cross, lookahead_m), cross


def _step_heading(step: MissionStep, progress: MissionProgress, nav: NavEstimate) -> float | None:
    if step.heading_deg is None:
        return None
    if step.heading_deg == "here":
        return progress.heading_rad if progress.heading_rad is not None else nav.heading_rad
    return math.radians(float(step.heading_deg))


def stopping_point(nav: NavEstimate, decel_m_s2: float) -> tuple[float, float]:
    """Where the boat stops if it brakes at ``decel_m_s2`` from its estimated ground velocity: v^2 / 2a
    ahead along its track, as ArduPilot's Loiter takes its hold point (AR_WPNav::get_stopping_location).
    0: where it is."""
    vn, ve = nav.x[2], nav.x[3]
    if decel_m_s2 <= 0.0:
        return nav.north_m, nav.east_m
    ahead_s = math.hypot(vn, ve) / (2.0 * decel_m_s2)    # distance v^2 / 2a = v * (v / 2a)
    return nav.north_m + vn * ahead_s, nav.east_m + ve * ahead_s


BRAKE_FROM_M_S = 0.2      # a hold: here entered slower than this holds at once
BRAKE_DONE_M_S = 0.1      # braking ends (the hold is taken) once the surge is under this ...
BRAKE_SETTLE_MAX_S = 30.0  # ... or this long after the set-point reached 0 (a current that keeps it moving)


def brakes_first(nav: NavEstimate, brake_decel_m_s2: float) -> bool:
    """Whether a hold here, entered now, brakes on the speed loop first (``braking_surge``)."""
    return brake_decel_m_s2 > 0.0 and nav.surge_m_s > BRAKE_FROM_M_S


def braking_surge(brake_from_m_s: float, braking_since_s: float, nav: NavEstimate, now_s: float,
                  brake_decel_m_s2: float) -> float | None:
    """The surge set-point while braking before a hold (falling from ``brake_from_m_s`` at
    ``brake_decel_m_s2``, then 0 until the boat has come to rest), or None once braking is over.
    Why brake on the speed loop: a slow drive (the mu_asv's mains lag 13.6 s) cannot stop at the
    position loop's pace; handed a hold point under way at 1 m/s, that loop ran the mains full astern
    for 7 s and the boat 2.7 m past the point and back (demo, seeds 1-2)."""
    elapsed = now_s - braking_since_s
    ramp = brake_from_m_s - brake_decel_m_s2 * elapsed
    if ramp > 0.0:
        return ramp
    ramp_s = brake_from_m_s / brake_decel_m_s2
    if abs(nav.surge_m_s) > BRAKE_DONE_M_S and elapsed < ramp_s + BRAKE_SETTLE_MAX_S:
        return 0.0
    return None


def mission_setpoint(mission: Mission, progress: MissionProgress, nav: NavEstimate, now_s: float,
                     guidance: Guidance) -> tuple[Setpoint, MissionProgress]:
    """``guidance``: the controller file's (line of sight, acceptance, stopping and braking)."""
    if progress.done or progress.step_index >= len(mission.steps):
        return Setpoint(), evolve(progress, done=True)
    step = mission.steps[progress.step_index]
    if progress.step_start_s is None:  # entering the step: capture what "here" means
        hold, brake_from = None, None
        if step.hold == "here" and brakes_first(nav, guidance.brake_decel_m_s2):
            brake_from = nav.surge_m_s    # brake first; the hold is taken where the boat comes to rest
        elif step.hold == "here":     # under way: where it can stop, not where it was (it would run past and back)
            hold = stopping_point(nav, guidance.stopping_decel_m_s2)
        elif step.north_m is not None or step.east_m is not None:
            hold = (step.north_m or 0.0, step.east_m or 0.0)
        elif step.lat_deg is not None and nav.origin is not None:
            hold = lat_lon_to_ned(step.lat_deg, step.lon_deg, nav.origin)
        progress = evolve(progress, step_start_s=now_s, hold_ned=hold, heading_rad=nav.heading_rad,
                           brake_from_m_s=brake_from, waypoint_index=0, leg_start_ned=(nav.north_m, nav.east_m))
    if now_s - progress.step_start_s >= step.duration_s:
        nxt = evolve(MissionProgress(), step_index=progress.step_index + 1)
        return mission_setpoint(mission, nxt, nav, now_s, guidance)
    # one Setpoint per tick, built with all it holds
    index, name = progress.step_index, step.name or f"step {progress.step_index + 1}"
    if step.neutral == "yes":
        return Setpoint(index, name, neutral=True), progress
    if step.waypoints and nav.origin is not None:
        i = progress.waypoint_index
        if i >= len(step.waypoints):
            return Setpoint(index, name, neutral=True), progress
        wp = step.waypoints[i]
        target = lat_lon_to_ned(wp.lat_deg, wp.lon_deg, nav.origin)
        if math.hypot(target[0] - nav.north_m, target[1] - nav.east_m) < guidance.acceptance_radius_m:
            progress = evolve(progress, waypoint_index=i + 1, leg_start_ned=target)
            return mission_setpoint(mission, progress, nav, now_s, guidance)
        heading, cross = line_of_sight(nav.north_m, nav.east_m, progress.leg_start_ned, target, guidance.lookahead_m)
        return Setpoint(index, name, neutral=False, surge_m_s=step.speed_m_s or 1.0, heading_rad=heading,
                        cross_track_m=cross), progress
    heading = _step_heading(step, progress, nav)
    held_heading = heading if heading is not None else progress.heading_rad
    if progress.brake_from_m_s is not None:
        surge = braking_surge(progress.brake_from_m_s, progress.step_start_s, nav, now_s, guidance.brake_decel_m_s2)
        if surge is not None:
            return Setpoint(index, name, neutral=False, surge_m_s=surge, heading_rad=held_heading), progress
        progress = evolve(progress, brake_from_m_s=None, hold_ned=stopping_point(nav, guidance.stopping_decel_m_s2))
    if progress.hold_ned is not None:
        return Setpoint(index, name, neutral=False, hold_north_m=progress.hold_ned[0], hold_east_m=progress.hold_ned[1],
                        heading_rad=held_heading), progress
    roll_rate = math.radians(step.roll_rate_deg_s) if step.roll_rate_deg_s is not None else None
    return Setpoint(index, name, neutral=False, surge_m_s=step.surge_m_s, heading_rad=heading,
                    roll_rate_rad_s=roll_rate), progress
