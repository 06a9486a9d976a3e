"""The evaluation's metrics on responses whose answers can be computed by hand."""
import math

import numpy as np
import pytest

from companion.metrics import sliding_condition, step_metrics


def test_first_order_step_response():
    tau, target = 2.0, 4.6
    t = np.arange(0.0, 40.0, 0.001)
    y = target * (1.0 - np.exp(-t / tau))
    m = step_metrics(t, y, 0.0, target)
    # inside 2 % for good once e^(-t/tau) <= 0.02: t = tau ln 50
    assert m.settling_time_s == pytest.approx(tau * math.log(50.0), abs=2e-3)
    assert m.overshoot_pct == 0.0
    # the last quarter (30..40 s) averages target (1 - ~e^-15): error ~1e-5 %
    assert m.steady_error_pct == pytest.approx(100 * np.mean(np.exp(-t[t >= 30.0] / tau)), rel=1e-3)


def test_second_order_overshoot_and_offset():
    zeta, wn = 0.5, 2.0
    t = np.arange(0.0, 30.0, 0.001)
    wd = wn * math.sqrt(1 - zeta ** 2)
    y = 0.98 * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * t)))
    m = step_metrics(t, y, 0.0, 1.0, band_pct=5.0)
    peak = 0.98 * (1 + math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2)))   # 16.3 % over 0.98
    assert m.overshoot_pct == pytest.approx((peak - 1.0) * 100, abs=0.01)
    assert m.steady_error_pct == pytest.approx(2.0, abs=1e-3)


def test_sliding_condition_on_an_ideal_reaching_phase():
    eta, phi, s0 = 1.0, 0.5, 3.0
    t = np.arange(0.0, 10.0, 0.01)
    t_reach = (s0 - phi) / eta               # S falls at exactly eta until the boundary layer
    s = np.where(t < t_reach, s0 - eta * t, phi * np.exp(-(t - t_reach) * eta / phi))
    c = sliding_condition(t, s, eta, phi)
    assert c.share_held == pytest.approx(1.0, abs=0.01)
    assert c.reaching_time_s == pytest.approx(t_reach, abs=0.011)
    assert c.reaching_bound_s == pytest.approx(s0 / eta)
    # half the rate: violated throughout, and the bound is missed
    slow = np.where(t < 2 * t_reach, s0 - 0.5 * eta * t, phi)
    c = sliding_condition(t, slow, eta, phi)
    assert c.share_held < 0.05 and c.reaching_time_s > c.reaching_bound_s
