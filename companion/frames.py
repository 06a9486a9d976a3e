"""The one state and frame convention used by the companion, the SITL and the tests.

Frames
  * NED: x north, y east, z down, origin at home; positions in metres.
  * Body (FRD): x forward, y starboard, z down, origin at the centre of gravity.
  * heading_rad: angle from north to the body x axis, clockwise seen from above
    (so east is +pi/2), wrapped to [-pi, pi).  roll_rad: positive starboard side down.
  * Body velocities are ground-relative: surge u and sway v in m/s, yaw rate r and roll
    rate p in rad/s (r = d heading / dt; p = d roll / dt for the small pitch we model).
  * Generalised forces are body forces X, Y in N and moments N (yaw), K (roll) in N m.

State vector (the index constants below are the only place positions are defined):
  [north_m, east_m, heading_rad, roll_rad, surge_m_s, sway_m_s, yaw_rate_rad_s, roll_rate_rad_s]

Directions given by users follow marine habit and say which way they mean:
  wind *from* a bearing (meteorological), waves *from* a bearing, current *towards* a bearing.
"""
from __future__ import annotations

import math

NORTH, EAST, HEADING, ROLL, SURGE, SWAY, YAW_RATE, ROLL_RATE = range(8)
STATE_SIZE = 8
STATE_NAMES = (
    "north_m", "east_m", "heading_rad", "roll_rad",
    "surge_m_s", "sway_m_s", "yaw_rate_rad_s", "roll_rate_rad_s",
)

GRAVITY_M_S2 = 9.80665
KGF_N = 9.80665
RHO_WATER_KG_M3 = 1025.0
RHO_AIR_KG_M3 = 1.224


def wrap_pi(angle_rad: float) -> float:
    """Wrap to [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def ned_to_body(north: float, east: float, heading_rad: float) -> tuple[float, float]:
    """Rotate a NED horizontal vector into body x (forward) and y (starboard)."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    return c * north + s * east, -s * north + c * east


def body_to_ned(x: float, y: float, heading_rad: float) -> tuple[float, float]:
    """Rotate a body horizontal vector into NED north and east."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    return c * x - s * y, s * x + c * y
