"""Navigation estimate from autopilot telemetry: pure, time passed in.

Position and velocity (NED, metres about an origin) come from GPS fixes through a small
constant-velocity Kalman filter, predicted at loop rate so the controllers get a usable
speed between 5 Hz fixes; heading, roll and their rates come from ATTITUDE.  Body surge and
sway are the filtered ground velocity rotated by the heading.  Every part carries the time
of its last measurement; ``ages`` tells how old each is, and nothing is trusted past the
limits the safety layer applies.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from companion.frames import ned_to_body
from companion.frozen import evolve

EARTH_RADIUS_M = 6378137.0


# the observations are named tuples: one is built for every message that brings one (50-60 a
# second), and a named tuple is built in a fifth of a frozen dataclass's time
class GpsObservation(NamedTuple):
    stamp_s: float
    lat_deg: float
    lon_deg: float
    speed_m_s: float
    course_deg: float
    fix_type: int
    eph_m: float


class AttitudeObservation(NamedTuple):
    stamp_s: float
    roll_rad: float
    heading_rad: float
    roll_rate_rad_s: float
    yaw_rate_rad_s: float


@dataclass(frozen=True)
class EstimatorParams:
    accel_std_m_s2: float = 0.3        # process noise of the constant-velocity model
    velocity_std_m_s: float = 0.08     # GPS velocity
    min_position_std_m: float = 0.3
    min_fix_type: int = 3

    @classmethod
    def from_navigation(cls, navigation) -> "EstimatorParams":
        """From a controller file's ``navigation:`` section (``config.controller.Navigation``)."""
        return cls(accel_std_m_s2=navigation.accel_std_m_s2)


@dataclass(frozen=True)
class NavEstimate:
    origin: tuple[float, float] | None = None   # lat, lon of the NED origin
    x: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # north, east, v_north, v_east
    p: tuple = ((100.0, 0.0, 1.0), (100.0, 0.0, 1.0))  # per axis (var p, cov pv, var v)
    kf_time_s: float | None = None
    position_stamp_s: float | None = None
    gps_fix_type: int = 0
    roll_rad: float = 0.0
    heading_rad: float = 0.0
    roll_rate_rad_s: float = 0.0
    yaw_rate_rad_s: float = 0.0
    attitude_stamp_s: float | None = None
    # the last fix's own ground velocity along the heading at that fix, unfiltered (the filter's
    # velocity, rotated by a heading that swings with the waves, reads the mean surge high)
    fix_surge_m_s: float | None = None

    @property
    def north_m(self) -> float:
        return self.x[0]

    @property
    def east_m(self) -> float:
        return self.x[1]

    @property
    def surge_m_s(self) -> float:
        return ned_to_body(self.x[2], self.x[3], self.heading_rad)[0]

    @property
    def sway_m_s(self) -> float:
        return ned_to_body(self.x[2], self.x[3], self.heading_rad)[1]

    def body_velocity(self) -> tuple[float, float]:
        """(``surge_m_s``, ``sway_m_s``) from one rotation."""
        return ned_to_body(self.x[2], self.x[3], self.heading_rad)

    def attitude_age_s(self, now_s: float) -> float:
        return math.inf if self.attitude_stamp_s is None else now_s - self.attitude_stamp_s

    def position_age_s(self, now_s: float) -> float:
        return math.inf if self.position_stamp_s is None else now_s - self.position_stamp_s


def lat_lon_to_ned(lat: float, lon: float, origin: tuple[float, float]) -> tuple[float, float]:
    lat0, lon0 = origin
    return (math.radians(lat - lat0) * EARTH_RADIUS_M,
            math.radians(lon - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0)))


class _Axis:
    """One NED axis of the constant-velocity Kalman filter.  North and east have independent
    noise, so the 4-state filter splits exactly into two 2-state ones, done on floats (the
    loop's whole budget is half a millisecond)."""

    __slots__ = ("p", "v", "pp", "pv", "vv")

    def __init__(self, p, v, pp, pv, vv):
        self.p, self.v, self.pp, self.pv, self.vv = p, v, pp, pv, vv

    def predict(self, dt: float, q: float) -> None:
        q2 = q * q
        self.p += self.v * dt
        pp = self.pp + 2 * dt * self.pv + dt * dt * self.vv + q2 * dt ** 4 / 4
        pv = self.pv + dt * self.vv + q2 * dt ** 3 / 2
        self.vv += q2 * dt * dt
        self.pp, self.pv = pp, pv

    def update_position(self, z: float, r: float) -> None:
        s = self.pp + r
        kp, kv = self.pp / s, self.pv / s
        innov = z - self.p
        self.p += kp * innov
        self.v += kv * innov
        self.pp, self.pv, self.vv = (1 - kp) * self.pp, (1 - kp) * self.pv, self.vv - kv * self.pv

    def update_velocity(self, z: float, r: float) -> None:
        s = self.vv + r
        kp, kv = self.pv / s, self.vv / s
        innov = z - self.v
        self.p += kp * innov
        self.v += kv * innov
        self.pp, self.pv, self.vv = self.pp - kp * self.pv, (1 - kv) * self.pv, (1 - kv) * self.vv


def update(est: NavEstimate, now_s: float, gps: list[GpsObservation], attitude: list[AttitudeObservation],
           params: EstimatorParams = EstimatorParams(), origin: tuple[float, float] | None = None) -> NavEstimate:
    """Advance the estimate to ``now_s`` with the observations that arrived since the last call."""
    changes: dict = {}
    if attitude:
        a = attitude[-1] if len(attitude) == 1 else max(attitude, key=lambda o: o.stamp_s)
        changes.update(roll_rad=a.roll_rad, heading_rad=a.heading_rad, roll_rate_rad_s=a.roll_rate_rad_s,
                       yaw_rate_rad_s=a.yaw_rate_rad_s, attitude_stamp_s=a.stamp_s)
    est_origin = est.origin if est.origin is not None else origin
    (n0, e0, vn0, ve0), (pn, pe) = est.x, est.p
    north, east = _Axis(n0, vn0, *pn), _Axis(e0, ve0, *pe)
    t = est.kf_time_s
    for g in (sorted(gps, key=lambda o: o.stamp_s) if len(gps) > 1 else gps):
        changes["gps_fix_type"] = g.fix_type
        if g.fix_type < params.min_fix_type:
            continue
        if est_origin is None:
            est_origin = (g.lat_deg, g.lon_deg)
        n, e = lat_lon_to_ned(g.lat_deg, g.lon_deg, est_origin)
        c = math.radians(g.course_deg)
        vn, ve = g.speed_m_s * math.cos(c), g.speed_m_s * math.sin(c)
        h = changes.get("heading_rad", est.heading_rad)
        changes["fix_surge_m_s"] = vn * math.cos(h) + ve * math.sin(h)
        if t is None:  # first fix: start the filter on it
            var = g.eph_m ** 2
            north, east = _Axis(n, vn, var, 0.0, 1.0), _Axis(e, ve, var, 0.0, 1.0)
        else:
            if g.stamp_s > t:
                north.predict(g.stamp_s - t, params.accel_std_m_s2)
                east.predict(g.stamp_s - t, params.accel_std_m_s2)
            r_pos = max(params.min_position_std_m, g.eph_m) ** 2
            r_vel = params.velocity_std_m_s ** 2
            north.update_position(n, r_pos)
            east.update_position(e, r_pos)
            north.update_velocity(vn, r_vel)
            east.update_velocity(ve, r_vel)
        t = max(t, g.stamp_s) if t is not None else g.stamp_s
        changes["position_stamp_s"] = g.stamp_s
    if t is not None and now_s > t:
        north.predict(now_s - t, params.accel_std_m_s2)
        east.predict(now_s - t, params.accel_std_m_s2)
        t = now_s
    changes.update(origin=est_origin, x=(north.p, east.p, north.v, east.v),
                   p=((north.pp, north.pv, north.vv), (east.pp, east.pv, east.vv)), kf_time_s=t)
    return evolve(est, **changes)
