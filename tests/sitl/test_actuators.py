"""Thruster curves, lags and rudder limits of the plant."""
import math

import pytest

from companion.config.vehicle import load_vehicle
from companion.frames import KGF_N
from companion.thruster_data import T200_PWM_US, T200_THRUST_KGF_12V
from sitl.actuators import interp_scalar, thrust_table
from sitl.vessel import Vessel


def _t200(voltage):
    return thrust_table(load_vehicle("mu_asv").actuators[0], voltage)


def test_t200_at_12v_matches_the_published_table():
    pwm, thrust = _t200(12.0)
    for p, kgf in zip(T200_PWM_US, T200_THRUST_KGF_12V):
        assert interp_scalar(p, pwm, thrust) == pytest.approx(kgf * KGF_N * (36.4 / (3.71 * KGF_N) if kgf > 0 else 28.6 / (2.90 * KGF_N)), rel=1e-9)
    assert interp_scalar(1900, pwm, thrust) == pytest.approx(36.4)
    assert interp_scalar(1100, pwm, thrust) == pytest.approx(-28.6)


@pytest.mark.parametrize("volts,fwd,rev", [(16.0, 51.4, 39.9), (20.0, 65.9, 49.4), (15.0, 47.9, 37.2)])
def test_t200_scales_with_voltage_and_is_asymmetric(volts, fwd, rev):
    pwm, thrust = _t200(volts)
    assert interp_scalar(1900, pwm, thrust) == pytest.approx(fwd, rel=1e-3)
    assert interp_scalar(1100, pwm, thrust) == pytest.approx(-rev, rel=1e-3)
    # same PWM offset either side of neutral: reverse is weaker
    assert -interp_scalar(1300, pwm, thrust) < interp_scalar(1700, pwm, thrust)


def test_t200_dead_band_is_zero():
    pwm, thrust = _t200(14.8)
    for p in (1464, 1480, 1500, 1520, 1536):
        assert interp_scalar(p, pwm, thrust) == 0.0
    assert interp_scalar(1550, pwm, thrust) > 0.0


def test_thrust_lag_reaches_63_percent_after_one_time_constant():
    v = load_vehicle("mu_asv")
    s = Vessel(v)
    bow = v.actuator_index("bow")
    pwm = [1500.0, 1500.0, 1900.0]
    steps = int(round(v.actuators[bow].lag_s / s.dt_s))
    for _ in range(steps):
        s.step(pwm)
    target = interp_scalar(1900.0, *thrust_table(v.actuators[bow], v.battery.voltage_v))
    assert s.actuator_outputs[bow] / target == pytest.approx(1 - math.exp(-1), abs=1e-9)


def test_rudder_respects_rate_and_angle_limits():
    v = load_vehicle("touristant")
    s = Vessel(v)
    rud = v.actuator_index("rudder")
    a = v.actuators[rud]
    for _ in range(50):  # 0.5 s
        s.step([1500.0, 1900.0])
    assert s.actuator_outputs[rud] == pytest.approx(math.radians(a.max_rate_deg_s) * 0.5, rel=1e-9)
    for _ in range(500):
        s.step([1500.0, 2100.0])  # beyond the PWM range: held at the angle limit
    assert s.actuator_outputs[rud] == pytest.approx(math.radians(a.max_angle_deg), rel=1e-12)
