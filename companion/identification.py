"""First-order-lag model identification from step tests (seed 002 eqs. (7)-(8)).

Pure functions: arrays in, fitted parameters out (no I/O).  Units follow the data:
give distance in mm and time in s to get E in mm/s as in seed 002's Table 2; give yaw
rate in rad/s to get rotational E in rad/s (Tables 3-4).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit


@dataclass(frozen=True)
class FirstOrderFit:
    gain_e: float           # E: steady-state rate (units of the data per second)
    time_constant_s: float  # tau
    offset: float           # C of eq. (8); 0 for eq. (7)
    r_squared: float
    rms_residual: float


def distance_model(t, e, tau, c):
    """Seed 002 eq. (8): L(t) = E t + E tau e^(-t/tau) + C (C = -E tau when L(0) = 0)."""
    return e * t + e * tau * np.exp(-t / tau) + c


def rate_model(t, e, tau):
    """Seed 002 eq. (7): dL/dt = E (1 - e^(-t/tau))."""
    return e * (1.0 - np.exp(-t / tau))


def _quality(y: np.ndarray, y_fit: np.ndarray) -> tuple[float, float]:
    resid = y - y_fit
    ss_tot = float(np.sum((y - np.mean(y)) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else 0.0
    return r2, float(np.sqrt(np.mean(resid ** 2)))


def fit_distance(t_s: np.ndarray, distance: np.ndarray) -> FirstOrderFit:
    """Fit eq. (8) to travelled distance; t starts at the step."""
    t, y = np.asarray(t_s, float), np.asarray(distance, float)
    n = len(t)
    slope = (y[-1] - y[n // 2]) / (t[-1] - t[n // 2])  # late slope ~ E
    tau0 = max(1e-3, t[-1] - y[-1] / slope) if slope > 0 else 1.0
    (e, tau, c), _ = curve_fit(distance_model, t, y, p0=(slope, tau0, -slope * tau0),
                               bounds=([-np.inf, 1e-4, -np.inf], [np.inf, 1e4, np.inf]), maxfev=20000)
    return FirstOrderFit(float(e), float(tau), float(c), *_quality(y, distance_model(t, e, tau, c)))


def fit_rate(t_s: np.ndarray, rate: np.ndarray) -> FirstOrderFit:
    """Fit eq. (7) to a measured rate (e.g. yaw rate); t starts at the step."""
    t, y = np.asarray(t_s, float), np.asarray(rate, float)
    e0 = float(np.mean(y[-max(1, len(y) // 10):]))
    target = 0.632 * e0
    idx = np.argmax(np.abs(y) >= abs(target)) if e0 != 0 else 0
    tau0 = max(float(t[idx]), 1e-3)
    (e, tau), _ = curve_fit(rate_model, t, y, p0=(e0, tau0),
                            bounds=([-np.inf, 1e-4], [np.inf, 1e4]), maxfev=20000)
    return FirstOrderFit(float(e), float(tau), 0.0, *_quality(y, rate_model(t, e, tau)))


STEADY_FROM_FRACTION = 1.0 / 3.0


def fit_rate_about_mean(t_s: np.ndarray, rate: np.ndarray) -> FirstOrderFit:
    """Eq. (7) for a rate that swings about its steady value once it has risen (a sub rolling on
    through its righting moment: slower where the moment opposes the roll, faster past it): E is
    the mean rate over the step's last two thirds, tau alone is fitted and held under a third of
    the step.  A free two-parameter fit there can trade a slow tau for a huge E on a rate that
    happens to grow over the step (a roll that starts against its righting moment)."""
    t, y = np.asarray(t_s, float), np.asarray(rate, float)
    late = t >= t[0] + STEADY_FROM_FRACTION * (t[-1] - t[0])
    e = float(np.mean(y[late]))
    tau_max = max(2e-4, STEADY_FROM_FRACTION * float(t[-1] - t[0]))
    target = 0.632 * e
    idx = np.argmax(y >= target) if e > 0 else np.argmax(y <= target)
    tau0 = min(max(float(t[idx]), 1e-3), 0.5 * tau_max)
    (tau,), _ = curve_fit(lambda tt, tau_: rate_model(tt, e, tau_), t, y, p0=(tau0,), bounds=([1e-4], [tau_max]),
                          maxfev=20000)
    return FirstOrderFit(e, float(tau), 0.0, *_quality(y, rate_model(t, e, tau)))
