"""Seed 002's simple dynamic positioning: distance SMC (eqs. (9)-(16)) and heading SMC (eq. (17)).

On the identified first-order model of eqs. (7)-(8), x_ddot = (E u - x_dot) / tau, written
here as x_ddot = f + b u with f = -x_dot / tau and b = E / tau (the source's B_L = [0, 1/E]
is garbled: E is a gain, not a compliance).  Distance, with the servo state z = int(e) dt,
e = x - x_d along the hull:
    sigma1 = S11 e + S12 e_dot + z                              (16), the surface of (12)
    sigma1_dot = 0  ->  u_eq = -(S11 e_dot + e + S12 f) / (S12 b)   (13)-(15) rebuilt
    u1 = u_eq - K1 sigma1 / (|sigma1| + alpha1)                  (16)
In sliding mode S12 s^2 + S11 s + 1 = 0.  Heading, basic SMC, chattering accepted:
    sigma2 = S21 (theta - theta_r) + theta_dot,  u2 = -K2 sigma2 / (|sigma2| + alpha2)   (17)

Units are the paper's: e in mm (E in mm/s per unit input gain), u in input gain (+-1 = full
PWM), so GA1/GA2 (Tables 5-6) keep their meaning; u_eq does not depend on the length unit,
only alpha1 does.  Every argument may be a float or a numpy array (one entry per candidate):
``sitl tune`` evaluates a whole generation in one call.  Pure.
"""
from __future__ import annotations

import numpy as np

from companion.frames import wrap_pi

MM_PER_M = 1000.0


def distance_smc(e_m, e_dot_m_s, integral_mm_s, e_forward_m_s, tau_forward_s, e_astern_m_s, tau_astern_s,
                 k1, alpha1_mm_s, s11_s, s12_s2, dt_s):
    """Returns (u1 input gain, new integral mm s, sigma1 mm s)."""
    e, e_dot = np.multiply(e_m, MM_PER_M), np.multiply(e_dot_m_s, MM_PER_M)
    forward = e <= 0.0                       # behind the point: the command drives ahead
    gain_mm_s = np.where(forward, e_forward_m_s, e_astern_m_s) * MM_PER_M
    tau = np.where(forward, tau_forward_s, tau_astern_s)
    b, f = gain_mm_s / tau, -e_dot / tau
    sigma1 = s11_s * e + s12_s2 * e_dot + integral_mm_s
    u_eq = -(s11_s * e_dot + e + s12_s2 * f) / (s12_s2 * b)
    u1 = u_eq - k1 * sigma1 / (np.abs(sigma1) + alpha1_mm_s)
    # anti-windup: the integral pushes u1 against sign(e); freeze it when that side is saturated
    winding = ((u1 >= 1.0) & (e < 0.0)) | ((u1 <= -1.0) & (e > 0.0))
    new_integral = np.where(winding, integral_mm_s, integral_mm_s + e * dt_s)
    return u1, new_integral, sigma1


def heading_smc(heading_err_rad, yaw_rate_rad_s, k2, alpha2_rad_s, s21_per_s):
    """Returns (u2 input gain, sigma2 rad/s); heading_err = theta - theta_r."""
    sigma2 = s21_per_s * wrap_pi(heading_err_rad) + yaw_rate_rad_s
    return -k2 * sigma2 / (np.abs(sigma2) + alpha2_rad_s), sigma2
