"""The disturbance observer and the dob law on a first-order plant, on simulated time."""
import math

import pytest

from companion.config.controller import SmcGains
from companion.control.disturbance import observe
from companion.control.smc import rate_smc

DT = 0.02


def test_observer_converges_to_a_constant_disturbance_at_its_bandwidth():
    # x_dot = -x + u + d with u = 0, d = 0.5: the estimate follows d with time constant 1/L
    x, d_hat, bw = 0.0, 0.0, 0.5
    for k in range(int(2.0 / bw / DT)):   # two time constants
        x_new = x + DT * (-x + 0.5)
        d_hat = observe(d_hat, x_new, x, -x, DT, bw)
        x = x_new
    assert d_hat == pytest.approx(0.5 * (1 - math.exp(-2.0)), rel=0.02)


def _track(e_true_over_model: float, law: str, disturbance: float = 0.3, t_end_s: float = 60.0):
    """Plant r_dot = (E_true g - r) / tau + d; the controller's model has E = 1, tau = 1."""
    gains = SmcGains(law=law, eta=0.5, phi=0.5, observer_bandwidth_rad_s=1.0)
    r, d_hat, x_prev, g_applied, integral = 0.0, 0.0, None, 0.0, 0.0
    target, peak = 1.0, 0.0
    for _ in range(int(t_end_s / DT)):
        if law == "dob":
            d_hat = observe(d_hat, r, x_prev, g_applied - r, DT, gains.observer_bandwidth_rad_s)
        f = -(target if law == "dob" else r)
        g, integral, _ = rate_smc(r, target, f, 1.0, gains, integral, DT, disturbance=d_hat)
        g_applied, x_prev = max(-3.0, min(3.0, g)), r
        r += DT * (e_true_over_model * g_applied - r + disturbance)
        peak = max(peak, r)
    return r, peak


@pytest.mark.parametrize("e_ratio", [0.5, 1.0, 1.5])
def test_dob_law_holds_the_rate_with_the_gain_wrong_by_half_and_an_unknown_disturbance(e_ratio):
    r, peak = _track(e_ratio, "dob")
    assert abs(r - 1.0) < 0.005, r            # steady error < 0.5 %
    assert peak < 1.05, peak                  # no runaway, overshoot < 5 %


def test_seed_law_leaves_the_disturbance_to_the_switching_gain():
    r, _ = _track(1.0, "seed")
    assert abs(r - 1.0) > 0.05, r             # the boundary layer's steady error: what dob removes
