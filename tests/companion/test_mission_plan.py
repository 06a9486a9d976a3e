"""The autopilot's mission -> the companion's guidance (pure): what is flown, what is skipped and why."""
import math

import pytest

from companion.config.controller import Guidance
from companion.estimation import NavEstimate
from companion.mission_plan import Kind, PlanProgress, convert, plan_setpoint
from companion.mission_protocol import Item

LAT0, LON0 = 35.0, 139.8
M_LAT = 1 / 111320.0


def _it(seq, cmd, lat=0.0, lon=0.0, p1=0.0, p2=0.0, p4=0.0, frame=6):
    return Item(seq, frame, cmd, 0, 1, p1, p2, 0.0, p4, int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0)


def test_convert_keeps_what_a_boat_flies_and_says_why_it_skips_the_rest():
    plan = convert([_it(0, 16, LAT0, LON0), _it(1, 178, p2=1.5, frame=2), _it(2, 16, LAT0 + 20 * M_LAT, LON0, p2=4.0),
                    _it(3, 17, p4=90.0), _it(4, 19, LAT0, LON0, p1=30.0), _it(5, 21), _it(6, 16, 0, 0),
                    _it(7, 16, LAT0, LON0, frame=1), _it(8, 20), _it(9, 183)])
    assert [(i.seq, i.kind) for i in plan.items] == [(1, Kind.SPEED), (2, Kind.WAYPOINT), (3, Kind.LOITER),
                                                     (4, Kind.LOITER), (8, Kind.RTL)]
    assert plan.items[0].speed_m_s == 1.5 and plan.items[1].radius_m == 4.0
    assert plan.items[2].lat_deg is None and plan.items[2].heading_deg == 90.0 and plan.items[2].hold_s is None
    assert plan.items[3].hold_s == 30.0 and plan.total == 9
    assert [s.text() for s in plan.skipped] == [
        "skipped #5 LAND: a boat does not land", "skipped #6 WAYPOINT: no position (lat/lon 0)",
        "skipped #7 WAYPOINT: frame 1 is not a global (lat/lon) frame",
        "skipped #9 cmd 183: not a command the companion flies"]


def _nav(n, e, heading_deg=0.0):
    return NavEstimate(x=(n, e, 0.0, 0.0), heading_rad=math.radians(heading_deg), origin=(LAT0, LON0))


def test_waypoint_then_loiter_time_then_the_end_holds_station():
    plan = convert([_it(0, 16, LAT0, LON0), _it(1, 178, p2=1.5, frame=2), _it(2, 16, LAT0 + 20 * M_LAT, LON0, p2=2.0),
                    _it(3, 19, LAT0 + 20 * M_LAT, LON0, p1=10.0)])
    args = (Guidance(), 1.0, None)
    sp, pr, ev = plan_setpoint(plan, PlanProgress(), _nav(0.0, 0.0), 0.0, *args)
    assert sp.step_index == 2 and sp.surge_m_s == 1.5 and ev == ()
    assert sp.cross_track_m == 0.0 and abs(sp.heading_rad) < 1e-6  # first leg: straight at it from where it is
    sp, pr, ev = plan_setpoint(plan, pr, _nav(5.0, 1.0), 1.0, *args)
    assert abs(sp.cross_track_m - 1.0) < 1e-6 and abs(sp.heading_rad + math.atan2(1.0, 8.0)) < 1e-6   # 1 m to starboard of the leg: steer to port
    sp, pr, ev = plan_setpoint(plan, pr, _nav(18.5, 0.5), 2.0, *args)   # inside param2 = 2 m of #2
    assert [e.seq for e in ev] == [2, 3]                      # #3 is on the same spot: reached at once
    assert sp.hold_north_m is not None and abs(sp.hold_north_m - 20.0) < 0.01 and sp.step_index == 3
    sp, pr, ev = plan_setpoint(plan, pr, _nav(19.0, 0.5), 11.9, *args)
    assert sp.step_index == 3 and not pr.done
    sp, pr, ev = plan_setpoint(plan, pr, _nav(19.0, 0.5), 12.0, *args)   # 10 s after arrival
    assert pr.done and sp.hold_north_m is not None and abs(sp.hold_north_m - 20.0) < 0.01


def test_rtl_goes_home_and_slows_down_to_hold_there():
    plan = convert([_it(0, 16, LAT0, LON0), _it(1, 20)])
    home = (LAT0 + 10 * M_LAT, LON0)
    sp, pr, _ = plan_setpoint(plan, PlanProgress(), _nav(30.0, 0.0, 180.0), 0.0, Guidance(), 2.0, home)
    assert sp.surge_m_s == 2.0 and abs(math.degrees(sp.heading_rad)) == 180.0
    sp, pr, _ = plan_setpoint(plan, pr, _nav(14.0, 0.0, 180.0), 1.0, Guidance(), 2.0, home)
    assert abs(sp.surge_m_s - 4.0 / 8.0) < 0.01                # 4 m out: distance / 8 s
    sp, pr, ev = plan_setpoint(plan, pr, _nav(11.0, 0.0, 180.0), 2.0, Guidance(), 2.0, home)
    assert [e.seq for e in ev] == [1] and abs(sp.hold_north_m - 10.0) < 0.01 and sp.surge_m_s is None


def test_the_approach_never_asks_the_boat_to_slow_faster_than_it_does():
    """The runaway monitor stops a boat 0.5 m/s over its set-point for 2 s: arriving at 1.5 m/s,
    the approach's set-point stays within 0.3 m/s under the surge."""
    plan = convert([_it(0, 16, LAT0, LON0), _it(1, 17, LAT0 + 20 * M_LAT, LON0)])
    fast = NavEstimate(x=(16.0, 0.0, 1.5, 0.0), heading_rad=0.0, origin=(LAT0, LON0))   # 4 m out at 1.5 m/s
    sp, _, _ = plan_setpoint(plan, PlanProgress(), fast, 0.0, Guidance(), 1.5, None)
    assert abs(sp.surge_m_s - 1.2) < 1e-9


def test_the_operators_hold_under_way_brakes_first_then_holds_where_the_boat_stops():
    """The ground station's hold (a loiter here) with the controller's brake_decel_m_s2: as a mission's
    hold: here step, the surge set-point falls at it and the hold is taken where the boat comes to
    rest (its stopping point at stopping_decel_m_s2); without it, or entered at rest, held at once."""
    from companion.mission_plan import hold_here_plan
    plan = hold_here_plan()
    args = (Guidance(stopping_decel_m_s2=0.2, brake_decel_m_s2=0.2), 1.0, None)    # guidance, speed, home

    def nav(n, vn):
        return NavEstimate(x=(n, 0.0, vn, 0.0), heading_rad=0.0, origin=(LAT0, LON0))
    sp, pr, _ = plan_setpoint(plan, PlanProgress(), nav(0.0, 1.0), 10.0, *args)
    assert sp.hold_north_m is None and sp.surge_m_s == 1.0 and sp.heading_rad == 0.0
    sp, pr, _ = plan_setpoint(plan, pr, nav(2.0, 0.9), 12.5, *args)
    assert sp.surge_m_s == 0.5 and sp.hold_north_m is None
    sp, pr, _ = plan_setpoint(plan, pr, nav(6.0, 0.3), 16.0, *args)      # the ramp is over, the boat not yet
    assert sp.surge_m_s == 0.0
    sp, pr, ev = plan_setpoint(plan, pr, nav(7.0, 0.04), 20.0, *args)   # at rest: held where it is
    assert sp.surge_m_s is None and sp.hold_north_m == pytest.approx(7.0 + 0.04 * 0.04 / 0.4)
    assert [e.seq for e in ev] == [0]
    sp, pr, _ = plan_setpoint(plan, pr, nav(7.5, 0.2), 21.0, *args)
    assert sp.hold_north_m == pytest.approx(7.0, abs=0.01)
    at_once, _, _ = plan_setpoint(plan, PlanProgress(), nav(0.0, 1.0), 10.0, Guidance(), 1.0, None)
    assert at_once.hold_north_m == 0.0 and at_once.surge_m_s is None
