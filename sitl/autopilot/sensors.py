"""What a Pixhawk's sensors report about the true state: GPS fixes and AHRS attitude.

Noise levels come from the SIM_* parameters; all noise comes from one seeded generator.
Positions convert NED <-> WGS-84 with a flat-earth approximation about home, which is
accurate to centimetres over the few kilometres a small boat covers.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

EARTH_RADIUS_M = 6378137.0


@dataclass(frozen=True)
class Home:
    lat_deg: float
    lon_deg: float
    alt_m: float
    heading_deg: float


def ned_to_lat_lon(north_m: float, east_m: float, home: Home) -> tuple[float, float]:
    lat = home.lat_deg + math.degrees(north_m / EARTH_RADIUS_M)
    lon = home.lon_deg + math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(home.lat_deg))))
    return lat, lon


@dataclass(frozen=True)
class GpsFix:
    lat_deg: float
    lon_deg: float
    alt_m: float
    vel_n_m_s: float
    vel_e_m_s: float
    fix_type: int
    satellites: int
    eph_cm: int

    @property
    def ground_speed_m_s(self) -> float:
        return math.hypot(self.vel_n_m_s, self.vel_e_m_s)

    @property
    def course_deg(self) -> float:
        return math.degrees(math.atan2(self.vel_e_m_s, self.vel_n_m_s)) % 360.0


class Sensors:
    def __init__(self, seed: int):
        self.rng = np.random.default_rng([seed, 7])  # independent of the sea's stream
        self.gps: GpsFix | None = None
        self.gyro_bias_z = 0.0

    def sample_gps(self, north, east, vel_n, vel_e, home: Home, disabled: bool, sats: int,
                   noise_m: float, vnoise_m_s: float) -> GpsFix:
        if disabled:
            self.gps = GpsFix(0.0, 0.0, 0.0, 0.0, 0.0, fix_type=1, satellites=0, eph_cm=9999)
            return self.gps
        n = north + self.rng.normal(0.0, noise_m)
        e = east + self.rng.normal(0.0, noise_m)
        lat, lon = ned_to_lat_lon(n, e, home)
        self.gps = GpsFix(lat, lon, home.alt_m, vel_n + self.rng.normal(0.0, vnoise_m_s),
                          vel_e + self.rng.normal(0.0, vnoise_m_s), fix_type=3 if sats >= 6 else 2,
                          satellites=sats, eph_cm=int(80 + 20 * noise_m))
        return self.gps

    def attitude(self, roll, pitch, yaw, roll_rate, yaw_rate, att_noise_deg, gyr_noise_deg_s, gyr_bias_z_deg_s):
        a, g = math.radians(att_noise_deg), math.radians(gyr_noise_deg_s)
        r = self.rng.normal(0.0, 1.0, 5)
        yaw_n = (yaw + a * r[2] + math.pi) % (2 * math.pi) - math.pi
        return (roll + a * r[0], pitch + a * r[1], yaw_n,
                roll_rate + g * r[3], 0.0, yaw_rate + g * r[4] + math.radians(gyr_bias_z_deg_s))
