"""Lumped-disturbance observer for the sliding-mode loops.  Pure.

Why an observer.  The seed laws (seed 000 eq. (14), seed 001 eqs. (30)-(34), seed 002
eq. (16)) reject what they do not model with the switching gain alone: K must exceed the
largest disturbance, and inside the boundary layer the loop is a proportional one of slope
K/phi.  At sea the unmodelled part is large and slow (wind, wave drift, current, a hull
20 % heavier than its file) and the actuators are slow (the mu_asv's main drive lags
13.6 s): a K big enough for the wind makes K/phi far faster than the drive, and the loop
becomes a relay, i.e. the limit cycles of the demo.  Boiko and Fridman (IEEE Trans. Autom.
Control 50(9), 2005, "Analysis of chattering in continuous sliding-mode controllers") show
that continuous higher-order laws (super-twisting) chatter the same way behind unmodelled
actuator dynamics, so a higher-order reaching law is not the cure.  Instead the
disturbance is estimated on line and cancelled in the equivalent control
(disturbance-observer-based SMC: Chen, IEEE/ASME Trans. Mechatronics 9(4), 2004,
"Disturbance observer based control for nonlinear systems"; Yang, Li and Yu, IEEE Trans.
Ind. Electron. 60(1), 2013, "Sliding-mode control for systems with mismatched uncertainties
via a disturbance observer"; for ships, the same idea as the integral/bias estimate in
Fossen's guidance and control handbook).  The switching gain then only covers the
observer's error, and the boundary layer is sized from the actuator's lag, not from the
sea.

The observer, for a loop x_dot = f(x) + b u + d with d slowly varying:
    d_hat_dot = L (x_dot - f(x) - b u_applied - d_hat)
i.e. the residual of the model low-passed with bandwidth L.  It is integrated from the
change of x between ticks, so x is never differentiated numerically.  ``u_applied`` is what
the actuators actually delivered by the companion's model of them (the allocator's
achieved force, after its lag and saturation model), so saturation does not wind the
estimate up and the drive's lag is not mistaken for a disturbance.
"""
from __future__ import annotations

import math


def observe(estimate: float, x: float, x_prev: float | None, model_rate: float, dt: float,
            bandwidth_rad_s: float) -> float:
    """One tick of the observer: ``model_rate`` = f(x) + b u_applied over the last tick;
    returns the new estimate of d (units of x per second).  The first tick only records x."""
    if x_prev is None or dt <= 0.0:
        return estimate
    gain = 1.0 - math.exp(-bandwidth_rad_s * dt)  # exact discretisation of the first-order filter
    return estimate + gain * ((x - x_prev) / dt - model_rate - estimate)


def observe_with_rate(estimate: float, rate: float, x: float, x_prev: float | None, model_rate: float, dt: float,
                      bandwidth_rad_s: float) -> tuple[float, float]:
    """A second-order observer for disturbances that change within a few ticks (wave forces on
    an actuator without lag): a critically damped alpha-beta tracker of the same residual that
    also estimates d's rate of change.  Returns (d at the middle of the last tick, its rate);
    ``predict`` moves it to the middle of the next tick, where the command acts.  Suited to
    clean measurements (its noise gain is higher than ``observe``'s)."""
    if x_prev is None or dt <= 0.0:
        return estimate, rate
    theta = math.exp(-bandwidth_rad_s * dt)
    alpha, beta = 1.0 - theta * theta, (1.0 - theta) ** 2
    predicted = estimate + rate * dt
    innovation = (x - x_prev) / dt - model_rate - predicted
    return predicted + alpha * innovation, rate + beta / dt * innovation


def predict(estimate: float, rate: float, ahead_s: float) -> float:
    return estimate + rate * ahead_s
