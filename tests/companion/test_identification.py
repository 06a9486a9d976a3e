"""Known answers for the first-order fits (seed 002 eqs. (7)-(8))."""
import numpy as np
import pytest

from companion.identification import distance_model, fit_distance, fit_rate, rate_model


@pytest.mark.parametrize("e,tau", [(630.4, 10.28), (315.5, 11.29), (1.78, 1.08)])
def test_distance_fit_recovers_known_parameters(e, tau):
    t = np.linspace(0, 60, 601)
    y = distance_model(t, e, tau, -e * tau)
    f = fit_distance(t, y)
    assert f.gain_e == pytest.approx(e, rel=1e-3)
    assert f.time_constant_s == pytest.approx(tau, rel=1e-3)
    assert f.r_squared > 0.9999


def test_rate_fit_with_noise_within_1_percent():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 15, 1501)
    y = rate_model(t, 1.36, 1.24) + rng.normal(0, 0.02, t.size)
    f = fit_rate(t, y)
    assert f.gain_e == pytest.approx(1.36, rel=0.01)
    assert f.time_constant_s == pytest.approx(1.24, rel=0.01)
