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
from dataclasses import dataclass, replace

import numpy as np

from companion.frames import ned_to_body

EARTH_RADIUS_M = 6378137.0


@dataclass(frozen=True)
class GpsObservation:
    stamp_s: float
    lat_deg: float
    lon_deg: float
    speed_m_s: float
    course_deg: float
    fix_type: int
    eph_m: float


@dataclass(frozen=True)
class AttitudeObservation:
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


@dataclass(frozen=True)
class NavEstimate:
    origin: tuple[float, float] | None = None   # lat, lon of the NED origin
    x: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # north, east, v_north, v_east
    p: tuple = tuple(tuple(100.0 if i == j else 0.0 for j in range(4)) for i in range(4))
    kf_time_s: float | None = None
    position_stamp_s: float | None = None
    gps_fix_type: int = 0
    roll_rad: float = 0.0
    heading_rad: float = 0.0
    roll_rate_rad_s: float = 0.0
    yaw_rate_rad_s: float = 0.0
    attitude_stamp_s: float | None = None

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

    def attitude_age_s(self, now_s: float) -> float:
        return math.inf if self.attitude_stamp_s is None else now_s - self.attitude_stamp_s

    def position_age_s(self, now_s: float) -> float:
        return math.inf if self.position_stamp_s is None else now_s - self.position_stamp_s


def lat_lon_to_ned(lat: float, lon: float, origin: tuple[float, float]) -> tuple[float, float]:
    lat0, lon0 = origin
    return (math.radians(lat - lat0) * EARTH_RADIUS_M,
            math.radians(lon - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0)))


def _predict(x, p, dt, q):
    f = np.array([[1, 0, dt, 0], [0, 1, 0, dt], [0, 0, 1, 0], [0, 0, 0, 1]], float)
    g = np.array([[0.5 * dt * dt, 0], [0, 0.5 * dt * dt], [dt, 0], [0, dt]])
    return f @ x, f @ p @ f.T + (q * q) * (g @ g.T)


def _update(x, p, h, z, r):
    s = h @ p @ h.T + r
    k = p @ h.T @ np.linalg.inv(s)
    x = x + k @ (z - h @ x)
    p = (np.eye(4) - k @ h) @ p
    return x, 0.5 * (p + p.T)


_H_POS = np.array([[1, 0, 0, 0], [0, 1, 0, 0]], float)
_H_VEL = np.array([[0, 0, 1, 0], [0, 0, 0, 1]], float)


def update(est: NavEstimate, now_s: float, gps: list[GpsObservation], attitude: list[AttitudeObservation],
           params: EstimatorParams = EstimatorParams(), origin: tuple[float, float] | None = None) -> NavEstimate:
    """Advance the estimate to ``now_s`` with the observations that arrived since the last call."""
    if attitude:
        a = max(attitude, key=lambda o: o.stamp_s)
        est = replace(est, roll_rad=a.roll_rad, heading_rad=a.heading_rad, roll_rate_rad_s=a.roll_rate_rad_s,
                      yaw_rate_rad_s=a.yaw_rate_rad_s, attitude_stamp_s=a.stamp_s)
    if origin is not None and est.origin is None:
        est = replace(est, origin=origin)
    x, p = np.array(est.x), np.array(est.p)
    t = est.kf_time_s
    for g in sorted(gps, key=lambda o: o.stamp_s):
        if g.fix_type < params.min_fix_type:
            est = replace(est, gps_fix_type=g.fix_type)
            continue
        if est.origin is None:
            est = replace(est, origin=(g.lat_deg, g.lon_deg))
        if t is None:  # first fix: start the filter on it
            n, e = lat_lon_to_ned(g.lat_deg, g.lon_deg, est.origin)
            c = math.radians(g.course_deg)
            x = np.array([n, e, g.speed_m_s * math.cos(c), g.speed_m_s * math.sin(c)])
            p = np.diag([g.eph_m ** 2, g.eph_m ** 2, 1.0, 1.0])
            t = g.stamp_s
        else:
            if g.stamp_s > t:
                x, p = _predict(x, p, g.stamp_s - t, params.accel_std_m_s2)
                t = g.stamp_s
            n, e = lat_lon_to_ned(g.lat_deg, g.lon_deg, est.origin)
            pos_std = max(params.min_position_std_m, g.eph_m)
            x, p = _update(x, p, _H_POS, np.array([n, e]), np.eye(2) * pos_std ** 2)
            c = math.radians(g.course_deg)
            x, p = _update(x, p, _H_VEL, np.array([g.speed_m_s * math.cos(c), g.speed_m_s * math.sin(c)]),
                           np.eye(2) * params.velocity_std_m_s ** 2)
        est = replace(est, position_stamp_s=g.stamp_s, gps_fix_type=g.fix_type)
    if t is not None and now_s > t:
        x, p = _predict(x, p, now_s - t, params.accel_std_m_s2)
        t = now_s
    return replace(est, x=tuple(float(v) for v in x), p=tuple(tuple(float(v) for v in row) for row in p), kf_time_s=t)
