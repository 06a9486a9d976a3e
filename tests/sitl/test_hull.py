"""First-principles checks of the rigid-body/hydrodynamic model."""
import math

import numpy as np
import pytest

from companion.config.vehicle import load_vehicle
from companion.frames import EAST, HEADING, NORTH, RHO_AIR_KG_M3, ROLL, SURGE
from sitl.actuators import interp_scalar, thrust_table
from sitl.hull import derivative, hull_coefficients
from sitl.vessel import Vessel

ZERO_FORCING = dict(X=0.0, Y=0.0, N=0.0, K=0.0, rud_x=0.0, rud_y=0.0, rud_n=0.0, wave_x=0.0, wave_y=0.0,
                    wave_n=0.0, cur_n=0.0, cur_e=0.0, wind_n=0.0, wind_e=0.0)


def _quadratic_drag(v):
    """Water X_|u|u plus the air drag of running through still air, 1/2 rho_a c_x A_F."""
    return -v.damping.x_abs_u_u_kg_m + 0.5 * RHO_AIR_KG_M3 * v.windage.c_x * v.windage.frontal_area_m2


def _run(vessel, pwm, seconds):
    for _ in range(int(round(seconds / vessel.dt_s))):
        x = vessel.step(pwm)
    return x


def test_steady_surge_is_the_thrust_drag_balance_linear_plus_quadratic():
    v = load_vehicle("otter")
    thrust = 2 * interp_scalar(1800.0, *thrust_table(v.actuators[0], v.battery.voltage_v))
    a, b = -v.damping.x_u_kg_s, _quadratic_drag(v)
    expected = (-a + math.sqrt(a * a + 4 * b * thrust)) / (2 * b)  # T = a U + b U^2
    x = _run(Vessel(v), [1800.0, 1800.0], 60.0)
    assert x[SURGE] == pytest.approx(expected, rel=0.01)
    assert x[SURGE] == pytest.approx(expected, rel=1e-6)  # and in fact to integration accuracy


def test_steady_surge_with_t200_thrusters():
    v = load_vehicle("mu_asv")
    thrust = 2 * interp_scalar(1700.0, *thrust_table(v.actuators[0], v.battery.voltage_v))
    expected = math.sqrt(thrust / _quadratic_drag(v))
    x = _run(Vessel(v), [1700.0, 1700.0, 1500.0], 150.0)  # main drive lag 13.6 s
    assert x[SURGE] == pytest.approx(expected, rel=0.01)


def test_coast_down_follows_the_quadratic_drag_closed_form():
    v = load_vehicle("touristant")
    m_eff = v.rigid_body.mass_kg - v.added_mass.x_udot_kg
    k = _quadratic_drag(v)
    u0 = 4.0
    s = Vessel(v)
    s.reset(state=[0, 0, 0, 0, u0, 0, 0, 0])
    for t_check in (5.0, 10.0, 20.0):
        x = _run(s, [1500.0, 1500.0], t_check - s.time_s)
        closed = u0 / (1.0 + u0 * k * t_check / m_eff)
        assert x[SURGE] == pytest.approx(closed, rel=1e-6)
    # distance: (m/k) ln(1 + u0 k t / m)
    assert x[NORTH] == pytest.approx(m_eff / k * math.log(1 + u0 * k * 20.0 / m_eff), rel=1e-6)


def test_kinematics_rotate_body_velocity_into_ned():
    c = hull_coefficients(load_vehicle("otter"))
    d = derivative([0, 0, math.pi / 2, 0, 1.0, 0.5, 0.1, 0.0], c, ZERO_FORCING, math)
    assert d[NORTH] == pytest.approx(-0.5)  # heading east: sway (to starboard) points south
    assert d[EAST] == pytest.approx(1.0)
    assert d[HEADING] == pytest.approx(0.1)


def test_auv_roll_oscillates_at_its_natural_frequency_and_decays():
    v = load_vehicle("auv_2dof")
    inertia = v.rigid_body.roll_inertia_kg_m2 - v.added_mass.k_pdot_kg_m2
    wn = math.sqrt(v.restoring.roll_restoring_n_m / inertia)
    zeta = -v.damping.k_p_kg_m2_s / (2 * wn * inertia)
    wd = wn * math.sqrt(1 - zeta ** 2)
    s = Vessel(v, dt_s=0.001)
    s.reset(state=[0, 0, 0, math.radians(10.0), 0, 0, 0, 0])
    roll = []
    for _ in range(4000):
        roll.append(s.step([1500.0, 1500.0])[ROLL])
    roll = np.array(roll)
    t = (np.arange(len(roll)) + 1) * s.dt_s
    up = np.where((roll[:-1] < 0) & (roll[1:] >= 0))[0]
    crossings = t[up] - roll[up] / (roll[up + 1] - roll[up]) * s.dt_s
    period = np.mean(np.diff(crossings))
    assert 2 * math.pi / period == pytest.approx(wd, rel=0.02)
    peaks = [roll[i] for i in range(1, len(roll) - 1) if roll[i - 1] < roll[i] > roll[i + 1] and roll[i] > 0]
    assert len(peaks) >= 3 and all(b < a for a, b in zip(peaks, peaks[1:]))
    assert peaks[0] < math.radians(10.0)
