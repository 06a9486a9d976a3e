"""Mission sequencing and line-of-sight waypoints, in the lockstep loop on the simulated boat."""
import math

import numpy as np
import pytest

from companion.config.controller import Guidance, load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from companion.estimation import NavEstimate
from companion.guidance import MissionProgress, line_of_sight, mission_setpoint
from sitl.closed_loop import run_closed_loop


def _deg(north_m, east_m):
    return 35.0 + math.degrees(north_m / 6378137.0), 139.8 + math.degrees(east_m / (6378137.0 * math.cos(math.radians(35.0))))


def test_line_of_sight_points_back_to_the_leg():
    heading, cross = line_of_sight(0.0, 5.0, (0.0, 0.0), (100.0, 0.0), lookahead_m=5.0)
    assert cross == pytest.approx(5.0) and heading == pytest.approx(-math.pi / 4)


def test_steps_follow_their_durations_and_capture_here():
    m = parse_mission({"name": "m", "steps": [{"duration_s": 10, "surge_m_s": 1.0, "heading_deg": "here"},
                                              {"duration_s": 5, "hold": "here", "heading_deg": 0}]}, "m")
    nav = NavEstimate(origin=(35.0, 139.8), x=(3.0, 4.0, 0.0, 0.0), heading_rad=0.7)
    sp, p = mission_setpoint(m, MissionProgress(), nav, 100.0, Guidance())
    assert (sp.step_index, sp.surge_m_s, sp.heading_rad) == (0, 1.0, 0.7)
    sp, p = mission_setpoint(m, p, nav, 110.0, Guidance())
    assert sp.step_index == 1 and (sp.hold_north_m, sp.hold_east_m) == (3.0, 4.0)
    sp, p = mission_setpoint(m, p, nav, 115.0, Guidance())
    assert sp.neutral and p.done


def test_waypoints_are_reached_in_order():
    v = load_vehicle("otter")
    wps = [(40.0, 0.0), (40.0, 40.0), (0.0, 40.0)]
    mission = parse_mission({"name": "square", "steps": [
        {"duration_s": 200, "speed_m_s": 1.5,
         "waypoints": [dict(zip(("lat_deg", "lon_deg"), _deg(n, e))) for n, e in wps]}]}, "m")
    ctrl = load_controller("touristant_surge_heading")
    tr = run_closed_loop(v, v, ctrl, mission)
    pos = tr.state[:, :2]
    hits = [int(np.argmax(np.hypot(pos[:, 0] - n, pos[:, 1] - e) < 3.0)) for n, e in wps]
    assert all(h > 0 for h in hits) and hits == sorted(hits)
    assert tr.setpoints[-1].neutral  # after the last waypoint the step idles


def test_a_hold_here_entered_under_way_holds_where_the_boat_can_stop():
    """ArduPilot's Loiter holds its stopping point, v^2 / 2a ahead along the track: held where the
    step began, the mu_asv ran 5.2 m past the point at 1 m/s and came back (demo); its station file
    brakes at 0.2 m/s^2, 2.5 m ahead."""
    from companion.guidance import stopping_point
    m = parse_mission({"name": "m", "steps": [{"duration_s": 60, "hold": "here", "heading_deg": 0}]}, "m")
    under_way = NavEstimate(origin=(35.0, 139.8), x=(3.0, 4.0, 0.6, 0.8), heading_rad=0.9)   # 1 m/s
    sp, _ = mission_setpoint(m, MissionProgress(), under_way, 100.0, Guidance(stopping_decel_m_s2=0.2))
    assert (sp.hold_north_m, sp.hold_east_m) == pytest.approx((3.0 + 0.6 * 2.5, 4.0 + 0.8 * 2.5))
    sp, _ = mission_setpoint(m, MissionProgress(), under_way, 100.0, Guidance())      # the default: 0
    assert (sp.hold_north_m, sp.hold_east_m) == (3.0, 4.0)
    at_rest = NavEstimate(origin=(35.0, 139.8), x=(3.0, 4.0, 0.02, -0.01))
    assert stopping_point(at_rest, 0.2) == pytest.approx((3.0, 4.0), abs=0.002)    # GPS noise moves it ~mm
    assert load_controller("mu_asv_station").guidance.stopping_decel_m_s2 == 0.2
    assert load_controller("otter_surge_heading").guidance.stopping_decel_m_s2 == 0.0


def test_the_pipeline_hands_its_controllers_stopping_decel_to_guidance():
    """The same under-way start through ``Pipeline.tick``: the mu_asv's file (0.2 m/s^2) holds 2.5 m
    ahead of a boat at 1 m/s north; a file without the setting holds where the step began."""
    from dataclasses import replace

    from companion.pipeline import Pipeline
    m = parse_mission({"name": "m", "steps": [{"duration_s": 60, "hold": "here", "heading_deg": 0}]}, "m")
    under_way = NavEstimate(origin=(35.0, 139.8), x=(3.0, 4.0, 1.0, 0.0), heading_rad=0.0, yaw_rate_rad_s=0.0)
    cfg = load_controller("mu_asv_station")
    for decel, ahead_m in ((cfg.guidance.stopping_decel_m_s2, 2.5), (0.0, 0.0)):
        at_once = replace(cfg.guidance, stopping_decel_m_s2=decel, brake_decel_m_s2=0.0)
        pipe = Pipeline(load_vehicle("mu_asv"), replace(cfg, guidance=at_once), m)
        sp = pipe.tick(under_way, 100.0, 0.02)[0]
        assert (sp.hold_north_m, sp.hold_east_m) == pytest.approx((3.0 + ahead_m, 4.0)), decel
    assert Guidance().stopping_decel_m_s2 == 0.0 and Guidance().brake_decel_m_s2 == 0.0
    # the file as shipped brakes first (brake_decel_m_s2 0.2): a surge set-point, no hold point yet
    sp = Pipeline(load_vehicle("mu_asv"), cfg, m).tick(under_way, 100.0, 0.02)[0]
    assert sp.hold_north_m is None and sp.surge_m_s == pytest.approx(1.0) and sp.heading_rad == 0.0


def test_a_hold_here_entered_under_way_brakes_on_the_speed_loop_then_holds_where_the_boat_stops():
    """brake_decel_m_s2: the surge set-point falls from the boat's surge at that rate, stays at 0 until
    the boat is under 0.1 m/s (or 30 s after the ramp), and the hold is then taken where it is (its
    stopping point at stopping_decel_m_s2).  Entered slower than 0.2 m/s, or with a hold point given,
    the hold starts at once."""
    from companion.guidance import BRAKE_SETTLE_MAX_S
    m = parse_mission({"name": "m", "steps": [{"duration_s": 100, "hold": "here", "heading_deg": 10}]}, "m")
    args = (Guidance(stopping_decel_m_s2=0.2, brake_decel_m_s2=0.2),)

    def nav(n, vn):
        return NavEstimate(origin=(35.0, 139.8), x=(n, 0.0, vn, 0.0), heading_rad=0.0)
    sp, p = mission_setpoint(m, MissionProgress(), nav(0.0, 1.0), 100.0, *args)
    assert sp.hold_north_m is None and sp.surge_m_s == pytest.approx(1.0) and sp.heading_rad == pytest.approx(
        math.radians(10))
    sp, p = mission_setpoint(m, p, nav(2.0, 0.8), 102.5, *args)
    assert sp.surge_m_s == pytest.approx(0.5) and sp.hold_north_m is None
    sp, p = mission_setpoint(m, p, nav(5.0, 0.4), 106.0, *args)     # the ramp is over, the boat not yet
    assert sp.surge_m_s == 0.0 and sp.hold_north_m is None
    sp, p = mission_setpoint(m, p, nav(6.0, 0.05), 110.0, *args)    # at rest: held here, 6 mm ahead
    assert (sp.hold_north_m, sp.hold_east_m) == pytest.approx((6.0 + 0.05 * 0.05 / 0.4, 0.0))
    assert sp.surge_m_s is None and sp.heading_rad == pytest.approx(math.radians(10))
    sp, p = mission_setpoint(m, p, nav(7.0, 0.3), 111.0, *args)     # and it stays held where it was taken
    assert sp.hold_north_m == pytest.approx(6.0, abs=0.01)
    # a current that keeps it moving: held 30 s after the ramp ended, wherever it is
    sp, p = mission_setpoint(m, MissionProgress(), nav(0.0, 1.0), 0.0, *args)
    for t in (5.0, 5.0 + BRAKE_SETTLE_MAX_S - 0.1):
        sp, p = mission_setpoint(m, p, nav(20.0, 0.3), t, *args)
        assert sp.surge_m_s == 0.0
    sp, p = mission_setpoint(m, p, nav(20.0, 0.3), 5.0 + BRAKE_SETTLE_MAX_S, *args)
    assert sp.hold_north_m == pytest.approx(20.0 + 0.09 / 0.4)
    slow, _ = mission_setpoint(m, MissionProgress(), nav(0.0, 0.15), 0.0, *args)
    assert slow.hold_north_m == pytest.approx(0.15 * 0.15 / 0.4) and slow.surge_m_s is None
    given = parse_mission({"name": "m", "steps": [{"duration_s": 100, "north_m": 30.0, "east_m": 0.0}]}, "m")
    sp, _ = mission_setpoint(given, MissionProgress(), nav(0.0, 1.0), 0.0, *args)
    assert (sp.hold_north_m, sp.hold_east_m) == (30.0, 0.0)
