"""Published thruster data and the one T200 curve, shared by the plant (``sitl/actuators.py``)
and the allocator's inverse (``companion/allocation.py``).

Blue Robotics T200 bollard thrust at 12 V (REFERENCE.md section 3) and the maxima at other
battery voltages.  The zero band 1464-1536 us is part of the measured table.
"""
from __future__ import annotations

import bisect

import numpy as np

from companion.frames import KGF_N

T200_PWM_US = (1100.0, 1200.0, 1300.0, 1400.0, 1450.0, 1464.0, 1536.0, 1550.0, 1600.0, 1700.0, 1800.0, 1900.0)
T200_THRUST_KGF_12V = (-2.90, -1.95, -1.02, -0.32, -0.07, 0.0, 0.0, 0.07, 0.39, 1.28, 2.46, 3.71)

T200_MAX_VOLTAGE_V = (12.0, 14.0, 16.0, 18.0, 20.0)
T200_MAX_FORWARD_N = (36.4, 44.4, 51.4, 59.0, 65.9)
T200_MAX_REVERSE_N = (28.6, 34.5, 39.9, 45.0, 49.4)

PWM_NEUTRAL_US = 1500.0
PWM_MIN_US = 1100.0
PWM_MAX_US = 1900.0
PWM_HALF_RANGE_US = 400.0  # neutral to either end


def interp(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Piecewise-linear through (xs, ys), clamped at the ends: np.interp for one float without
    its per-call cost.  The one interpolation of the thruster maps (plant and allocator)."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect.bisect_right(xs, x)
    x0, x1 = xs[i - 1], xs[i]
    return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)


def t200_max_thrust_n(voltage_v: float) -> tuple[float, float]:
    """(forward, reverse) maximum thrust in N at a battery voltage (published maxima, linear between)."""
    return (float(np.interp(voltage_v, T200_MAX_VOLTAGE_V, T200_MAX_FORWARD_N)),
            float(np.interp(voltage_v, T200_MAX_VOLTAGE_V, T200_MAX_REVERSE_N)))


def t200_curve(voltage_v: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The one T200 curve: (pwm_us, thrust_n) breakpoints at a battery voltage, the 12 V table's
    shape with each side scaled to the maximum published for the voltage (its reverse side is
    weaker: the forward/reverse asymmetry).  The dead band is the table's zeros."""
    fwd, rev = t200_max_thrust_n(voltage_v)
    fwd_scale = fwd / (T200_THRUST_KGF_12V[-1] * KGF_N)
    rev_scale = rev / (-T200_THRUST_KGF_12V[0] * KGF_N)
    return T200_PWM_US, tuple(k * KGF_N * (fwd_scale if k > 0 else rev_scale) for k in T200_THRUST_KGF_12V)
