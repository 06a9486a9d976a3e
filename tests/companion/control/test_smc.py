"""The SMC laws on plants whose answers are known by hand."""
import math

import pytest

from companion.config.controller import PositionSmc, SmcGains
from companion.control.smc import boundary, heading_to_yaw_rate, position_smc, rate_smc


def test_boundary_layer_forms():
    assert boundary(0.05, 0.1, "sat") == pytest.approx(0.5)
    assert boundary(5.0, 0.1, "sat") == 1.0 and boundary(-5.0, 0.1, "sat") == -1.0
    assert boundary(1.0, 1.0, "sigmoid") == pytest.approx(0.5)  # sigma / (|sigma| + alpha)


def test_seed000_surge_law_components():
    """X_prop = -(X_res + X_uu u|u|) - K1 sat(S/phi), K1 = |(m - X_udot) eta| (seed 000 eqs. (12)-(14))."""
    m11, x_uu, u, u_d, eta, phi = 18.93, -6.76, 1.0, 1.5, 0.4, 0.1
    f = x_uu * u * abs(u) / m11
    cmd, _, d = rate_smc(u, u_d, f, 1 / m11, SmcGains(eta=eta, phi=phi), 0.0, 0.02)
    assert d.equivalent == pytest.approx(-x_uu * u * abs(u))
    assert d.gain == pytest.approx(m11 * eta)
    assert d.switching == pytest.approx(+m11 * eta)  # S = -0.5 saturates: full push forward
    assert cmd == pytest.approx(d.equivalent + d.switching)


def test_rate_smc_satisfies_the_sliding_condition_on_its_model():
    """On x_dot = f + b u exactly, S S_dot <= -eta |S| outside the boundary layer."""
    b, eta, x, x_d = 0.5, 0.8, 3.0, 1.0
    f = -0.3 * x
    u, _, d = rate_smc(x, x_d, f, b, SmcGains(eta=eta, phi=0.01), 0.0, 0.01)
    s_dot = f + b * u
    assert d.s * s_dot <= -eta * abs(d.s) + 1e-12


def test_rate_smc_converges_and_integral_removes_a_constant_disturbance():
    gains = SmcGains(eta=0.5, phi=0.2, integral_per_s=0.5)
    x, integral, dt, dist = 0.0, 0.0, 0.01, -0.4
    for _ in range(6000):
        u, integral, _ = rate_smc(x, 2.0, -x, 1.0, gains, integral, dt)
        x += (-x + u + dist) * dt  # the model does not know dist
    assert x == pytest.approx(2.0, abs=1e-3)


def test_reaching_time_within_the_bound():
    """|S(0)| / eta bounds the time to reach the boundary layer."""
    gains = SmcGains(eta=1.0, phi=0.01)
    x, t, dt = 3.0, 0.0, 1e-3
    while abs(x) > gains.phi:
        u, _, _ = rate_smc(x, 0.0, -0.2 * x, 2.0, gains, 0.0, dt)
        x += (-0.2 * x + 2.0 * u) * dt
        t += dt
    assert t <= 3.0 / 1.0 + dt


def test_integral_freezes_against_a_reported_limit():
    gains = SmcGains(eta=0.5, phi=1.0, integral_per_s=1.0)
    _, i_free, _ = rate_smc(0.5, 1.0, 0.0, 1.0, gains, 0.0, 0.1, limit=0)
    _, i_held, _ = rate_smc(0.5, 1.0, 0.0, 1.0, gains, 0.0, 0.1, limit=+1)
    assert i_free == pytest.approx(-0.05) and i_held == 0.0


def test_position_smc_sliding_dynamics_are_the_chosen_polynomial():
    """On e_ddot = u (f = 0, b = 1) with sigma held at 0: S12 e'' + S11 e' + e = 0."""
    g = PositionSmc(s11=3.0, s12=2.0, eta=0.5, alpha=0.01, max_speed_m_s=100.0)
    e, v, z, dt = 1.0, 0.0, 0.0, 1e-3
    for _ in range(40000):
        u, z, _ = position_smc(e, v, 0.0, 1.0, g, z, dt)
        v += u * dt
        e += v * dt
    assert abs(e) < 0.01


def test_heading_loop():
    # the outer loop wraps: from 350 deg to 10 deg is +20 deg, not -340
    assert heading_to_yaw_rate(math.radians(350), math.radians(10), 0.5, 1.0)[0] == pytest.approx(0.5 * math.radians(20))
    assert heading_to_yaw_rate(0.0, math.radians(170), 5.0, 0.3)[0] == 0.3
    # PI: the integral adds ki * int(e); it is frozen while the set-point saturates, and bounded
    e = math.radians(10)
    r, z = heading_to_yaw_rate(0.0, e, 0.5, 1.0, 2.0, 0.1, 0.02)
    assert r == pytest.approx(0.5 * e + 0.1 * 2.0) and z == pytest.approx(2.0 + e * 0.02)
    r, z = heading_to_yaw_rate(0.0, math.radians(170), 5.0, 0.3, 1.0, 0.1, 0.02)
    assert r == 0.3 and z == 1.0
    _, z = heading_to_yaw_rate(0.0, e, 0.01, 1.0, 9.9, 0.1, 1.0)
    assert z == pytest.approx(1.0 / 0.1)                # |ki z| <= the maximum rate


def test_heading_loop_feeds_the_set_points_own_rate_forward():
    """A set-point turning at 3 deg/s (a weathervane's) asks that rate with no error left to drive
    it (a proportional loop alone rests rate / gain behind: 3.75 deg at 0.8 /s), saturated as
    the rest."""
    turning = math.radians(3.0)
    assert heading_to_yaw_rate(0.0, 0.0, 0.8, 1.0, heading_d_rate=turning)[0] == pytest.approx(turning)
    assert heading_to_yaw_rate(0.0, turning / 0.8, 0.8, 1.0)[0] == pytest.approx(turning)
    assert heading_to_yaw_rate(0.0, math.radians(20), 0.8, 0.3, heading_d_rate=turning)[0] == 0.3
