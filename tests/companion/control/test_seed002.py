"""Seed 002 eqs. (16)-(17) in the paper's units, on floats and on arrays of candidates."""
import math

import numpy as np
import pytest

from companion.config.controller import load_controller
from companion.config.schema import ConfigError
from companion.config.vehicle import load_vehicle
from companion.control.seed002 import distance_smc, heading_smc
from companion.pipeline import check_pairing

E_FWD, TAU_FWD, E_AST, TAU_AST = 1.92, 10.22, 1.50, 9.0


def test_distance_law_term_by_term_in_mm():
    e_m, e_dot, z, dt = -0.01, 0.001, 20.0, 0.02
    k1, a1, s11, s12 = 0.01, 5.0, 2.0, 1.5
    u1, z1, sigma1 = distance_smc(e_m, e_dot, z, E_FWD, TAU_FWD, E_AST, TAU_AST, k1, a1, s11, s12, dt)
    e, ed = -10.0, 1.0                            # mm, mm/s
    b, f = 1920.0 / TAU_FWD, -ed / TAU_FWD        # behind the point: forward E and tau
    sig = s11 * e + s12 * ed + z
    assert sigma1 == pytest.approx(sig)
    assert u1 == pytest.approx(-(s11 * ed + e + s12 * f) / (s12 * b) - k1 * sig / (abs(sig) + a1))
    assert z1 == pytest.approx(z + e * dt)
    # ahead of the point the astern model applies
    u_a, _, _ = distance_smc(0.5, 0.0, 0.0, E_FWD, TAU_FWD, E_AST, TAU_AST, 0.0, a1, s11, s12, dt)
    assert u_a == pytest.approx(-500.0 / (s12 * 1500.0 / TAU_AST))


def test_integral_freezes_when_the_command_saturates_into_the_error():
    # far behind: u1 >= 1 and e < 0 -> the integral would wind further
    u1, z1, _ = distance_smc(-20.0, 0.0, 3.0, E_FWD, TAU_FWD, E_AST, TAU_AST, 0.001, 0.5, 0.07, 6e-4, 0.02)
    assert u1 > 1.0 and z1 == 3.0


def test_length_unit_only_enters_through_alpha1():
    # u_eq is invariant to mm vs m: with K1 = 0 the command is the same for e in m with E in m/s
    # (here checked against the hand formula in metres)
    e, ed, s11, s12 = -0.3, 0.05, 0.5, 0.2
    u1, _, _ = distance_smc(e, ed, 0.0, E_FWD, TAU_FWD, E_AST, TAU_AST, 0.0, 1.0, s11, s12, 0.02)
    assert u1 == pytest.approx(-(s11 * ed + e - s12 * ed / TAU_FWD) / (s12 * E_FWD / TAU_FWD))


def test_heading_law_and_wrap():
    u2, sigma2 = heading_smc(math.radians(10), 0.05, 20.59, 2.15e-2, 26.24)   # GA1 heading gains
    assert sigma2 == pytest.approx(26.24 * math.radians(10) + 0.05)
    assert u2 == pytest.approx(-20.59 * sigma2 / (abs(sigma2) + 2.15e-2))
    _, s_wrapped = heading_smc(math.radians(350), 0.0, 1.0, 1.0, 1.0)
    assert s_wrapped == pytest.approx(math.radians(-10))


def test_arrays_give_the_floats_results():
    rng = np.random.default_rng(3)
    e, ed, z = rng.normal(0, 2, 50), rng.normal(0, 0.3, 50), rng.normal(0, 100, 50)
    k1, a1, s11, s12 = 10 ** rng.uniform(-4, 0, 50), 10 ** rng.uniform(-3, 2, 50), 10 ** rng.uniform(-2, 1, 50), \
        10 ** rng.uniform(-3, 1, 50)
    ua, za, sa = distance_smc(e, ed, z, E_FWD, TAU_FWD, E_AST, TAU_AST, k1, a1, s11, s12, 0.02)
    for i in range(50):
        u, zz, s = distance_smc(e[i], ed[i], z[i], E_FWD, TAU_FWD, E_AST, TAU_AST, k1[i], a1[i], s11[i], s12[i], 0.02)
        assert (ua[i], za[i], sa[i]) == pytest.approx((float(u), float(zz), float(s)), rel=1e-12)


def test_distance_loop_settles_on_its_own_model():
    """On the exact first-order model: while sigma1 is reached the servo holds e = S12 b K1
    (sigma1_dot = e there); once sigma1 = 0, S12 s^2 + S11 s + 1 brings e to 0."""
    s11, s12, k1, a1, dt = 3.0, 2.0, 0.5, 50.0, 0.02
    x, v, z = -2.0, 0.0, 0.0                 # m, m/s, mm s
    for _ in range(int(120 / dt)):
        u, z, _ = distance_smc(x, v, z, E_FWD, TAU_FWD, E_FWD, TAU_FWD, k1, a1, s11, s12, dt)
        u = float(np.clip(u, -1, 1))
        v += (E_FWD * u - v) / TAU_FWD * dt
        x += v * dt
    assert abs(x) < 0.002 and abs(v) < 0.002


def test_seed002_law_refused_on_a_physical_vehicle():
    with pytest.raises(ConfigError, match="station.law.*first-order"):
        check_pairing(load_vehicle("mu_asv"), load_controller("mu_asv_ga1"))
