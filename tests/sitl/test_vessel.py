"""Determinism and batch = singles."""
import dataclasses

import numpy as np
import pytest

from companion.config.vehicle import load_vehicle
from sitl.environment import EnvironmentConfig
from sitl.vessel import Vessel, VesselBatch

SEA = EnvironmentConfig(wind_speed_m_s=12.0, wind_from_deg=60.0, gust_std_m_s=2.0, wave_hs_m=0.6,
                        current_speed_m_s=0.4, current_to_deg=200.0)


def _pwm_sequence(n_steps, n_act, seed):
    rng = np.random.default_rng(seed)
    return 1500.0 + 350.0 * np.sin(np.linspace(0, 12, n_steps))[:, None] * rng.uniform(-1, 1, n_act)


def _trajectory(vehicle, seed, pwm):
    s = Vessel(vehicle, SEA, seed=seed)
    return np.array([s.step(p) for p in pwm])


def test_same_seed_same_trajectory_other_seed_other_sea():
    v = load_vehicle("touristant")
    pwm = _pwm_sequence(1500, 2, 0)
    a, b, c = _trajectory(v, 3, pwm), _trajectory(v, 3, pwm), _trajectory(v, 4, pwm)
    assert np.array_equal(a, b)
    assert np.max(np.abs(a - c)) > 0.1


def test_reset_replays_the_run():
    v = load_vehicle("mu_asv")
    pwm = _pwm_sequence(500, 3, 1)
    s = Vessel(v, SEA, seed=9)
    first = np.array([s.step(p) for p in pwm])
    s.reset()
    second = np.array([s.step(p) for p in pwm])
    assert np.array_equal(first, second)


@pytest.mark.parametrize("name", ["mu_asv", "touristant", "auv_2dof", "otter"])
def test_batch_equals_stepping_each_alone(name):
    base = load_vehicle(name)
    n, steps = 5, 1500
    # N parameter sets (mass varies) and N seas (seeds vary), each driven differently
    vehicles = [dataclasses.replace(base, rigid_body=dataclasses.replace(base.rigid_body,
                                                                         mass_kg=base.rigid_body.mass_kg * (1 + 0.1 * i)))
                for i in range(n)]
    seeds = [10 + i for i in range(n)]
    pwms = [_pwm_sequence(steps, len(base.actuators), i) for i in range(n)]
    batch = VesselBatch(vehicles, environments=SEA, seeds=seeds)
    states = [batch.step(np.stack([p[k] for p in pwms])).copy() for k in range(steps)]
    batch_traj = np.array(states)  # (steps, 8, n)
    for i in range(n):
        single = _trajectory(vehicles[i], seeds[i], pwms[i])
        assert np.max(np.abs(single - batch_traj[:, :, i])) <= 1e-9


def test_batch_virtual_inputs_equal_single():
    v = load_vehicle("touristant")
    singles = [Vessel(v, SEA, seed=s) for s in (1, 2)]
    batch = VesselBatch(v, n=2, environments=SEA, seeds=[1, 2])
    for k in range(800):
        xp, d1, d2 = 800.0 * np.sin(k / 90), 0.3 * np.cos(k / 70), 0.2 * np.sin(k / 50)
        b = batch.step_virtual([xp, xp], [d1, d1], [d2, d2])
        for i, s in enumerate(singles):
            s.step_virtual(xp, d1, d2)
    for i, s in enumerate(singles):
        assert np.max(np.abs(np.array(s.state) - b[:, i])) <= 1e-9


def test_virtual_inputs_follow_seed_001_state_space_form():
    """With the hull at rest, delta_1 only moves v_dot by (T2 Y_d + T3 N_d) delta_1, eq. (17)."""
    from sitl.hull import hull_coefficients
    v = load_vehicle("touristant")
    c, vi = hull_coefficients(v), v.virtual_inputs
    s = Vessel(v, dt_s=1e-4)
    x = s.step_virtual(0.0, 0.2, 0.0)
    b1 = c["t2"] * vi.y_delta_n_rad + c["t3"] * vi.n_delta_n_m_rad
    assert x[5] / s.dt_s == pytest.approx(b1 * 0.2, rel=1e-3)
    assert abs(x[6]) < 1e-6 * abs(x[5])
