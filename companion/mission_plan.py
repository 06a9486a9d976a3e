"""The autopilot's mission as the companion's guidance.  Pure: no I/O, no clock; time passed in.

``convert``: the MISSION_ITEM_INT list (seq 0 = home, as ArduPilot stores it) -> a ``Plan`` of the
items the companion can fly and the ones it skips, each with why.  ``plan_setpoint``: one tick of
guidance along the plan -> the same ``Setpoint`` the YAML missions give the controllers, the new
progress, and what happened (``Reached``: ArduPilot's MISSION_ITEM_REACHED and "Reached waypoint
#N", as Rover words it).  ``PlanGuide`` carries the progress between ticks and the operator's overrides (go to
a point and hold, hold here, change speed) for the ``Pipeline``.

What it flies, as ArduPilot Rover does where it can:
- NAV_WAYPOINT: line of sight from where the leg started; reached within param2 (acceptance radius,
  m) or the controller's default; param1 > 0 holds station there that many seconds.
- NAV_LOITER_UNLIM / NAV_LOITER_TIME (param1 s): go to the point, then station keeping on it;
  heading param4 (UNLIM's yaw, degrees) when given, else the arrival heading, which the station
  controller's weathervane turns into the weather.  Lat/lon 0/0 means "here", as in ArduPilot.
- DO_CHANGE_SPEED: param2 m/s (-1 or 0: no change) for the legs after it.
- NAV_RETURN_TO_LAUNCH: to home (HOME_POSITION), then hold there (a boat cannot stop otherwise).
After the last item the boat holds station where the mission ended.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from companion.config.controller import Guidance
from companion.estimation import NavEstimate, lat_lon_to_ned
from companion.guidance import Setpoint, braking_surge, brakes_first, line_of_sight, stopping_point
from companion.mission_protocol import Item
from companion.names import NamedEnum

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LOITER_UNLIM = 17
MAV_CMD_NAV_LOITER_TURNS = 18
MAV_CMD_NAV_LOITER_TIME = 19
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_JUMP = 177
MAV_CMD_DO_CHANGE_SPEED = 178
GLOBAL_FRAMES = frozenset({0, 3, 5, 6, 10, 11})   # GLOBAL(_INT), RELATIVE_ALT(_INT), TERRAIN_ALT(_INT)
MAV_FRAME_MISSION = 2
WHY_NOT = {MAV_CMD_NAV_LOITER_TURNS: "circling a point is not flown (use LOITER_TIME: station keeping)",
           MAV_CMD_NAV_LAND: "a boat does not land", MAV_CMD_NAV_TAKEOFF: "a boat does not take off",
           MAV_CMD_DO_JUMP: "jumps are not followed (the mission runs once)"}
NAMES = {MAV_CMD_NAV_WAYPOINT: "WAYPOINT", MAV_CMD_NAV_LOITER_UNLIM: "LOITER_UNLIM",
         MAV_CMD_NAV_LOITER_TIME: "LOITER_TIME", MAV_CMD_NAV_RETURN_TO_LAUNCH: "RTL",
         MAV_CMD_DO_CHANGE_SPEED: "DO_CHANGE_SPEED", MAV_CMD_NAV_LOITER_TURNS: "LOITER_TURNS",
         MAV_CMD_NAV_LAND: "LAND", MAV_CMD_NAV_TAKEOFF: "TAKEOFF", MAV_CMD_DO_JUMP: "DO_JUMP"}


APPROACH_S = 8.0          # towards a point to hold: surge at most distance / 8 s (1 m/s from 8 m out) ...
APPROACH_MIN_M_S = 0.25   # ... but not slower than this, so that it still gets there against the weather
APPROACH_LAG_M_S = 0.3    # ... nor more than this under the boat's surge


class Kind(NamedEnum):
    WAYPOINT = "WAYPOINT"
    LOITER = "LOITER"
    SPEED = "SPEED"
    RTL = "RTL"


@dataclass(frozen=True)
class PlanItem:
    seq: int                           # the autopilot's mission seq (what progress reports)
    kind: Kind
    lat_deg: float | None = None       # None: here (loiter) / home (RTL)
    lon_deg: float | None = None
    radius_m: float | None = None      # None: the controller's acceptance radius
    hold_s: float | None = None        # time on station after arriving; None: for ever
    heading_deg: float | None = None
    speed_m_s: float | None = None


@dataclass(frozen=True)
class Skipped:
    seq: int
    command: int
    why: str

    def text(self) -> str:
        return f"skipped #{self.seq} {NAMES.get(self.command, f'cmd {self.command}')}: {self.why}"


@dataclass(frozen=True)
class Plan:
    items: tuple[PlanItem, ...]
    skipped: tuple[Skipped, ...] = ()
    total: int = 0                     # items on the autopilot without home (MISSION_CURRENT.total)


def _point(it: Item) -> tuple[float, float] | None:
    if it.x == 0 and it.y == 0:
        return None
    return it.x * 1e-7, it.y * 1e-7


def convert(items: tuple[Item, ...] | list[Item]) -> Plan:
    out: list[PlanItem] = []
    skipped: list[Skipped] = []
    for it in items:
        if it.seq == 0:
            continue    # ArduPilot's home, not a mission item
        cmd = it.command
        if cmd in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_UNLIM, MAV_CMD_NAV_LOITER_TIME) \
                and it.frame not in GLOBAL_FRAMES:
            skipped.append(Skipped(it.seq, cmd, f"frame {it.frame} is not a global (lat/lon) frame"))
            continue
        p = _point(it)
        if cmd == MAV_CMD_NAV_WAYPOINT:
            if p is None:
                skipped.append(Skipped(it.seq, cmd, "no position (lat/lon 0)"))
                continue
            out.append(PlanItem(it.seq, Kind.WAYPOINT, p[0], p[1], radius_m=it.param2 if it.param2 > 0 else None,
                                hold_s=max(0.0, it.param1)))
        elif cmd in (MAV_CMD_NAV_LOITER_UNLIM, MAV_CMD_NAV_LOITER_TIME):
            unlim = cmd == MAV_CMD_NAV_LOITER_UNLIM
            heading = it.param4 if unlim and math.isfinite(it.param4) else None
            if cmd == MAV_CMD_NAV_LOITER_TIME and it.param1 <= 0:
                skipped.append(Skipped(it.seq, cmd, f"loiter time {it.param1:g} s: give param1 > 0"))
                continue
            out.append(PlanItem(it.seq, Kind.LOITER, *(p if p else (None, None)),
                                hold_s=None if unlim else it.param1, heading_deg=heading))
        elif cmd == MAV_CMD_DO_CHANGE_SPEED:
            if it.param2 > 0:
                out.append(PlanItem(it.seq, Kind.SPEED, speed_m_s=it.param2))
            else:
                skipped.append(Skipped(it.seq, cmd, f"speed {it.param2:g} m/s: no change"))
        elif cmd == MAV_CMD_NAV_RETURN_TO_LAUNCH:
            out.append(PlanItem(it.seq, Kind.RTL))
        else:
            skipped.append(Skipped(it.seq, cmd, WHY_NOT.get(cmd, "not a command the companion flies")))
    return Plan(tuple(out), tuple(skipped), max(0, len(items) - 1))


@dataclass(frozen=True)
class Reached:
    seq: int
    distance_m: float
    hold_s: float | None = None     # the time it will stay (None: for ever)

    def text(self) -> str:
        """Rover's words (mode_auto.cpp), so that the operator reads what ArduPilot would say."""
        if self.hold_s:
            return f"Reached waypoint #{self.seq}. Loiter for {int(self.hold_s)} seconds"
        return f"Reached waypoint #{self.seq}"


@dataclass(frozen=True)
class PlanProgress:
    index: int = 0                                  # into Plan.items
    speed_m_s: float | None = None                  # DO_CHANGE_SPEED / the operator; None: the default
    leg_start_ned: tuple[float, float] | None = None
    target_ned: tuple[float, float] | None = None   # the current item's point, fixed when it starts
    arrived_s: float | None = None
    heading_rad: float | None = None                # the heading held on station
    done: bool = False
    end_ned: tuple[float, float] | None = None      # where the mission ended: held
    brake_from_m_s: float | None = None             # a loiter here entered under way: braking from this surge
    braking_since_s: float = 0.0

    @property
    def on_station(self) -> bool:
        return self.arrived_s is not None


def _target(item: PlanItem, nav: NavEstimate, home: tuple[float, float] | None) -> tuple[float, float]:
    if item.kind is Kind.RTL:
        return lat_lon_to_ned(home[0], home[1], nav.origin) if home is not None else (0.0, 0.0)
    if item.lat_deg is None:
        return nav.north_m, nav.east_m
    return lat_lon_to_ned(item.lat_deg, item.lon_deg, nav.origin)


def current_seq(plan: Plan, progress: PlanProgress) -> int:
    """The seq MISSION_CURRENT reports: the item being flown, or the total past the end."""
    if progress.done or progress.index >= len(plan.items):
        return plan.total
    return plan.items[progress.index].seq


def plan_setpoint(plan: Plan, progress: PlanProgress, nav: NavEstimate, now_s: float, guidance: Guidance,
                  default_speed_m_s: float, home: tuple[float, float] | None
                  ) -> tuple[Setpoint, PlanProgress, tuple[Reached, ...]]:
    """``guidance``: the controller file's.  Its stopping and braking decelerations serve a loiter
    here (the operator's hold, a LOITER at 0/0) entered under way: it brakes on the speed loop first
    and holds where the boat comes to rest, as a mission's hold: here step does (``guidance.py``)."""
    events: list[Reached] = []
    for _ in range(len(plan.items) + 1):   # DO items and reached points advance within one tick
        if progress.done or progress.index >= len(plan.items):
            end = progress.end_ned or progress.target_ned or (nav.north_m, nav.east_m)
            heading = progress.heading_rad if progress.heading_rad is not None else nav.heading_rad
            progress = replace(progress, done=True, end_ned=end, heading_rad=heading)
            return (Setpoint(step_index=plan.total + 1, step_name="mission end: holding", neutral=False,
                             hold_north_m=end[0], hold_east_m=end[1], heading_rad=heading), progress, tuple(events))
        item = plan.items[progress.index]
        if item.kind is Kind.SPEED:
            progress = replace(progress, index=progress.index + 1, speed_m_s=item.speed_m_s)
            continue
        name = f"{item.kind} #{item.seq}"
        here = item.kind is Kind.LOITER and item.lat_deg is None
        if progress.target_ned is None and progress.brake_from_m_s is None and here and brakes_first(
                nav, guidance.brake_decel_m_s2):
            progress = replace(progress, brake_from_m_s=nav.surge_m_s, braking_since_s=now_s,
                               heading_rad=nav.heading_rad)
        if progress.brake_from_m_s is not None:
            surge = braking_surge(progress.brake_from_m_s, progress.braking_since_s, nav, now_s,
                                  guidance.brake_decel_m_s2)
            if surge is not None:
                return (Setpoint(step_index=item.seq, step_name=name, neutral=False, surge_m_s=surge,
                                 heading_rad=progress.heading_rad), progress, tuple(events))
            progress = replace(progress, brake_from_m_s=None, arrived_s=None,
                               target_ned=stopping_point(nav, guidance.stopping_decel_m_s2),
                               leg_start_ned=progress.leg_start_ned or (nav.north_m, nav.east_m))
        if progress.target_ned is None:    # entering the item
            progress = replace(progress, target_ned=_target(item, nav, home), arrived_s=None,
                               leg_start_ned=progress.leg_start_ned or (nav.north_m, nav.east_m))
        target = progress.target_ned
        if progress.arrived_s is None:
            dist = math.hypot(target[0] - nav.north_m, target[1] - nav.east_m)
            radius = item.radius_m or guidance.acceptance_radius_m
            if dist > radius:
                heading, cross = line_of_sight(nav.north_m, nav.east_m, progress.leg_start_ned, target,
                                               guidance.lookahead_m)
                if math.hypot(target[0] - progress.leg_start_ned[0], target[1] - progress.leg_start_ned[1]) < 1e-6:
                    heading, cross = math.atan2(target[1] - nav.east_m, target[0] - nav.north_m), 0.0
                speed = progress.speed_m_s or default_speed_m_s
                if item.kind is not Kind.WAYPOINT or item.hold_s:   # it will hold there: arrive slowly,
                    # but never ask to slow down faster than the boat does: the set-point stays within
                    # APPROACH_LAG_M_S of the surge (the runaway monitor stops a boat 0.5 m/s over it)
                    speed = min(speed, max(APPROACH_MIN_M_S, dist / APPROACH_S, nav.surge_m_s - APPROACH_LAG_M_S))
                return (Setpoint(step_index=item.seq, step_name=name, neutral=False, surge_m_s=speed,
                                 heading_rad=heading, cross_track_m=cross), progress, tuple(events))
            events.append(Reached(item.seq, dist, item.hold_s))
            held = math.radians(item.heading_deg) if item.heading_deg is not None else nav.heading_rad
            progress = replace(progress, arrived_s=now_s, heading_rad=held)
        if item.kind is not Kind.RTL and item.hold_s is not None and now_s - progress.arrived_s >= item.hold_s:
            progress = replace(progress, index=progress.index + 1, leg_start_ned=target, target_ned=None,
                               arrived_s=None, end_ned=target)
            continue
        return (Setpoint(step_index=item.seq, step_name=name, neutral=False, hold_north_m=target[0],
                         hold_east_m=target[1], heading_rad=progress.heading_rad), progress, tuple(events))
    raise AssertionError("unreachable: every pass advances or returns")


def goto_plan(lat_deg: float, lon_deg: float, heading_deg: float | None, radius_m: float | None = None) -> Plan:
    """The operator's "go here and hold" (DO_REPOSITION, SET_POSITION_TARGET_GLOBAL_INT)."""
    return Plan((PlanItem(0, Kind.LOITER, lat_deg, lon_deg, radius_m=radius_m, heading_deg=heading_deg),), (), 0)


def hold_here_plan() -> Plan:
    """The operator's "hold" / "pause": station keeping where the boat is."""
    return Plan((PlanItem(0, Kind.LOITER),), (), 0)


class PlanGuide:
    """What the ``Pipeline`` asks for a set-point when the guidance comes from the ground station.
    ``mission``: the autopilot's plan; ``override``: go-to / hold from the operator, which wins
    until ``resume()``.  ``events``: reached items since the runtime last took them."""

    def __init__(self, default_speed_m_s: float, home=None):
        self.default_speed_m_s = default_speed_m_s
        self.home = home                    # (lat, lon) of HOME_POSITION, for RTL
        self.mission: Plan | None = None
        self.progress = PlanProgress()
        self.override: Plan | None = None
        self.override_progress = PlanProgress()
        self.speed_m_s: float | None = None  # the operator's DO_CHANGE_SPEED
        self.events: list[Reached] = []

    def set_mission(self, plan: Plan) -> None:
        self.mission, self.progress = plan, PlanProgress()

    def goto(self, plan: Plan) -> None:
        self.override, self.override_progress = plan, PlanProgress(speed_m_s=self.speed_m_s)

    def resume(self) -> None:
        self.override = None

    def change_speed(self, speed_m_s: float) -> None:
        self.speed_m_s = speed_m_s
        self.progress = replace(self.progress, speed_m_s=speed_m_s)
        self.override_progress = replace(self.override_progress, speed_m_s=speed_m_s)

    @property
    def active(self) -> bool:
        return self.override is not None or self.mission is not None

    def setpoint(self, nav: NavEstimate, now_s: float, guidance: Guidance) -> Setpoint:
        if self.override is not None:
            sp, self.override_progress, _ = plan_setpoint(self.override, self.override_progress, nav, now_s,
                                                          guidance, self.default_speed_m_s, self.home)
            return replace(sp, step_index=-2, step_name="go to" if self.override.items[0].lat_deg else "hold")
        if self.mission is None:
            return Setpoint()
        sp, self.progress, ev = plan_setpoint(self.mission, self.progress, nav, now_s, guidance,
                                              self.default_speed_m_s, self.home)
        self.events.extend(ev)
        return sp


AUTOPILOT = "autopilot"   # ``companion run --mission autopilot``: fly the mission stored in the autopilot
AUTOPILOT_PROFILES = ("station-keeping",)   # it holds station at loiters, at the end and until it has a mission


def waiting_mission():
    """What the companion flies until the autopilot's mission is downloaded (and when it is empty):
    station keeping where it is, on the heading it has."""
    from companion.config.mission import parse_mission
    return parse_mission({"name": "autopilot mission", "source": AUTOPILOT,
                          "steps": [{"name": "waiting for the autopilot's mission", "duration_s": 1e6, "hold": "here",
                                     "heading_deg": "here"}]}, "<autopilot>")
