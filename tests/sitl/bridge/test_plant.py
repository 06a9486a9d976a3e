"""The plant behind the servo outputs: wiring by servo_channel/function, the IMU's view."""
from __future__ import annotations

import math

import pytest

from companion.config.vehicle import load_vehicle
from sitl.bridge.plant import GRAVITY_M_S2, BridgePlant, servo_map
from sitl.environment import EnvironmentConfig
from sitl.vessel import Vessel


def test_servo_map_follows_the_vehicle_files():
    assert [l.describe() for l in servo_map(load_vehicle("mu_asv"))] == [
        "SERVO1 (73 ThrottleLeft) -> main_port", "SERVO2 (74 ThrottleRight) -> main_starboard",
        "SERVO3 (54 RCIN4) -> bow"]
    assert [l.describe() for l in servo_map(load_vehicle("motorboat"))] == [
        "SERVO1 (26 GroundSteering) -> rudder", "SERVO3 (70 Throttle) -> throttle"]


def test_at_rest_the_accelerometer_reads_minus_g_and_no_rates():
    p = BridgePlant(load_vehicle("mu_asv"))
    s = p.step([1500] * 16, 0.005)
    assert s.accel_body_m_s2 == pytest.approx((0.0, 0.0, -GRAVITY_M_S2), abs=1e-12)
    assert s.gyro_rad_s == (0.0, 0.0, 0.0) and s.velocity_ned_m_s == (0.0, 0.0, 0.0)
    assert s.timestamp_s == pytest.approx(0.005)


def test_no_pulses_is_neutral_and_unused_channels_are_ignored():
    p = BridgePlant(load_vehicle("mu_asv"))
    assert p.actuator_pwm([0] * 16) == (1500.0, 1500.0, 1500.0)
    assert p.actuator_pwm([1600, 1700, 1400] + [1900] * 13) == (1600.0, 1700.0, 1400.0)


def test_same_trajectory_as_the_vessel_and_imu_consistent_with_it():
    """Through the bridge's SERVOn wiring the plant is ``Vessel`` itself; the IMU's specific force
    integrates back to the NED velocity it reports (what the firmware's EKF relies on)."""
    vehicle = load_vehicle("mu_asv")
    env = EnvironmentConfig(wind_speed_m_s=5.0, wind_from_deg=30.0, wave_hs_m=0.2)
    p = BridgePlant(vehicle, env, seed=3)
    ref = Vessel(vehicle, env, dt_s=0.005, seed=3)
    dt = 0.005
    vel = [0.0, 0.0]
    for k in range(4000):   # 20 s: both mains ahead, then a bow push
        servo = [1700, 1650, 1500 if k < 2000 else 1650] + [0] * 13
        s = p.step(servo, dt)
        ref.step([servo[0], servo[1], servo[2]])
        psi, phi = s.attitude_rad[2], s.attitude_rad[0]
        ax, ay, az = s.accel_body_m_s2
        # body -> NED (phi is 0 for this 3-DOF hull), minus the -g of gravity
        an, ae = math.cos(psi) * ax - math.sin(psi) * ay, math.sin(psi) * ax + math.cos(psi) * ay
        assert az == pytest.approx(-GRAVITY_M_S2, abs=1e-9) and phi == 0.0
        vel[0] += an * dt
        vel[1] += ae * dt
    assert p.vessel.state == pytest.approx(ref.state, abs=1e-12)
    assert vel == pytest.approx(list(s.velocity_ned_m_s[:2]), abs=1e-9)
    assert s.gyro_rad_s[2] == pytest.approx(ref.state[6], abs=1e-12)
    assert math.hypot(*s.velocity_ned_m_s[:2]) > 0.15   # it did move (0.18 m/s: the mains lag 13.6 s)


def test_reset_goes_back_to_rest_at_home():
    p = BridgePlant(load_vehicle("otter"))
    for _ in range(400):
        p.step([1800, 1700] + [0] * 14, 0.005)
    assert p.truth()["north_m"] > 0.5
    p.reset()
    s = p.step([1500] * 16, 0.005)
    assert s.position_ned_m == (0.0, 0.0, 0.0) and s.timestamp_s == pytest.approx(0.005)


def test_a_new_frame_rate_keeps_the_state():
    p = BridgePlant(load_vehicle("otter"))
    for _ in range(200):
        p.step([1800, 1800] + [0] * 14, 0.005)
    before = list(p.vessel.state)
    p.step([1800, 1800] + [0] * 14, 0.0025)
    assert p.vessel.dt_s == 0.0025
    assert p.vessel.state[0] == pytest.approx(before[0] + before[4] * 0.0025, rel=1e-3)
