"""The disturbance observer and the dob law on a first-order plant, on simulated time."""
import math
from dataclasses import replace

import pytest

from companion.config.controller import SmcGains, load_controller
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


def _estimates(filter_s: float, noise: float, seed: int = 3, ticks: int = 2000):
    """profiles._disturbance on x_dot = d (d = 0.3, no input) measured with white noise."""
    import numpy as np

    from companion.profiles import ControlInternal, _disturbance
    rng = np.random.default_rng(seed)
    g = SmcGains(observer_bandwidth_rad_s=1.6, observer_filter_s=filter_s)
    internal, x, out = ControlInternal(), 0.0, []
    for _ in range(ticks):
        x += DT * 0.3
        store = dict(internal.observers)
        out.append(_disturbance("yaw_rate", g, x + rng.normal(0.0, noise), 0.0, internal, DT, store))
        internal = ControlInternal(observers=store)
    return np.array(out)


def test_the_estimates_filter_takes_the_tick_rate_noise_out_and_keeps_the_disturbance():
    """The observer differences the measurement, so a yaw rate read with 0.3 deg/s of noise puts
    0.3 deg/s * sqrt(2) / 20 ms into its input each tick; observer_filter_s 0.05 (the mu_asv's)
    cuts the estimate's tick-to-tick change about threefold and leaves its mean on d."""
    noise = math.radians(0.3)
    raw, smooth = _estimates(0.0, noise), _estimates(0.05, noise)
    assert abs(smooth[-1000:].mean() - 0.3) < 0.01 and abs(raw[-1000:].mean() - 0.3) < 0.01
    change = lambda e: float(abs(e[1:] - e[:-1])[-1000:].mean())   # noqa: E731
    assert change(smooth) < 0.4 * change(raw), (change(smooth), change(raw))
    assert _estimates(0.05, 0.0)[-1] == pytest.approx(0.3, rel=1e-3)   # no noise: no lag left at the end


def test_the_surge_observer_sees_no_disturbance_on_a_hull_that_is_its_model():
    """The observer compares the filtered speed (measurement_filter_s, the wave filter) with the
    model driven by the thrust applied: the thrust through the same filter, or a change of thrust
    reads as a disturbance for the filter's time (the mu_asv's 1 s: 3.2 N on a 0.3 -> 1 m/s step,
    now 0.23 N; on the campaign's speed steps 56 -> 58 of 67 passed)."""
    from companion.config.vehicle import load_vehicle
    from companion.estimation import NavEstimate
    from companion.guidance import Setpoint
    from companion.profiles import ControlInternal, control
    from companion.vehicle_model import PhysicalModel
    cfg = load_controller("mu_asv_station")
    assert cfg.surge.measurement_filter_s == 1.0
    model = PhysicalModel.from_vehicle(load_vehicle("mu_asv"))
    internal, u, seen, dt = ControlInternal(), 0.0, [], 0.02
    for k in range(2000):   # 40 s: 0.3 m/s, then 1 m/s from 5 s
        sp = Setpoint(step_index=0, neutral=False, surge_m_s=1.0 if k * dt >= 5.0 else 0.3)
        cmd, internal, diag = control(cfg.profile, model, cfg, NavEstimate(x=(0.0, 0.0, u, 0.0), fix_surge_m_s=u),
                                      sp, internal, dt)
        internal = replace(internal, applied={"X": cmd.tau[0]})   # the thrust there at once, on the model's hull
        u += dt * (model.surge_terms(u, 0.0, 0.0) + cmd.tau[0]) / model.m11
        seen.append(abs(diag["surge_d"]) * model.m11)
    assert max(seen) < 0.5, max(seen)
    assert u == pytest.approx(1.0, abs=0.01)
