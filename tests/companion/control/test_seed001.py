"""Seed 001 eqs. (30)-(34) written out against the generic rate SMC, and closed on the plant."""
import math

import pytest

from companion.config.vehicle import load_vehicle
from companion.control.seed001 import seed001_control
from companion.vehicle_model import PhysicalModel
from sitl.vessel import Vessel


def _sat(x):
    return max(-1.0, min(1.0, x))


def test_equations_30_32_34_term_by_term():
    v = load_vehicle("touristant")
    m = PhysicalModel.from_vehicle(v)
    vi = v.virtual_inputs
    u, sway, r, eta, phi = 3.0, 0.4, 0.5, 1.0, 1.0
    c = seed001_control(m, u, sway, r, 4.6, 1.0, 1.0, eta, phi)
    t1, h = 1.0 / m.m11, vi.thrust_deduction
    U, V, N = m.surge_terms(u, sway, r), m.sway_terms(u, sway, r), m.yaw_terms(u, sway, r)
    U += vi.x_delta_delta_n_rad2 * c.delta2_rad ** 2
    assert c.x_prop_n == pytest.approx(-U / (1 - h) - abs(eta / (t1 * (1 - h))) * _sat((u - 4.6) / phi))
    b2 = m.t2 * vi.y_delta_n_rad + m.t3 * vi.n_delta_n_m_rad
    # the paper's |eta / b| with b > 0; here b2 < 0 (Y_delta < 0 in our convention), so sign(b2) enters
    assert b2 < 0
    assert c.delta1_rad == pytest.approx(-(m.t2 * V + m.t3 * N) / b2 + abs(eta / b2) * _sat((sway - 1.0) / phi))
    b3 = m.t4 * vi.y_delta_n_rad + m.t5 * vi.n_delta_n_m_rad
    assert c.delta2_rad == pytest.approx(-(m.t4 * V + m.t5 * N) / b3 - math.copysign(abs(eta / b3), b3) * _sat((r - 1.0) / phi))


def test_reaches_the_papers_set_points_on_the_simulated_touristant():
    v = load_vehicle("touristant")
    m = PhysicalModel.from_vehicle(v)
    s = Vessel(v)
    for _ in range(3000):  # 30 s
        x = s.state
        c = seed001_control(m, x[4], x[5], x[6], 4.6, 1.0, 1.0, 1.0, 1.0)
        s.step_virtual(c.x_prop_n, c.delta1_rad, c.delta2_rad)
    x = s.state
    assert x[4] == pytest.approx(4.6, rel=0.01) and x[5] == pytest.approx(1.0, rel=0.01)
    assert x[6] == pytest.approx(1.0, rel=0.01)
