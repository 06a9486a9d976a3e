"""Sliding-mode control laws of the three seed papers, in one reusable form.

Rate SMC (first order, n = 1): for a rate x with model x_dot = f + b u,
    S = x - x_d,  sigma = S + k_i * integral(S)               (integral optional)
    u = u_eq - K sign(b) B(sigma),  u_eq = (x_d_dot - f - k_i S) / b,  K = max(k_min, |eta / b|) unless given
This is seed 000 eq. (14) (surge, b = 1/(m - X_udot)) and eq. (26) (roll), seed 001
eq. (30) (b = T_1 (1 - h)), eq. (32) (b = T_2 Y_d + T_3 N_d) and eq. (34) (b = T_4 Y_d + T_5 N_d).
B is sat(sigma/phi) or sigma/(|sigma| + alpha) (seed 002 eq. (16)).

Position SMC with integral servo (seed 002 eqs. (9)-(16), rebuilt from the standard
equivalent-control derivation because the source's matrices are garbled):
    sigma = S11 e + S12 e_dot + z,  z = integral(e),  e = x - x_d,  plant e_ddot = f + b u
    sigma_dot = 0  ->  u_eq = -(S11 e_dot + e + S12 f) / (S12 b),  u = u_eq - K1 B(sigma)
In sliding mode S12 s^2 + S11 s + 1 = 0: stable for S11, S12 > 0.

Seed 002's own heading law (eq. (17)) and its distance law in the paper's units live in
``companion.control.seed002``.

Anti-windup: the integral only runs inside the boundary layer (|S| <= phi; during reaching
the switching term does the work, and integrating a large S there only winds up), and
``limit``, the allocator's report from the previous tick (+1 the command hit its upper
limit, -1 its lower, 0 free), stops it growing in the direction that pushes into the limit.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from companion.config.controller import PositionSmc, SmcGains
from companion.frames import wrap_pi


def boundary(sigma: float, width: float, kind: str) -> float:
    if kind == "sat":
        x = sigma / width
        return -1.0 if x < -1.0 else 1.0 if x > 1.0 else x
    return sigma / (abs(sigma) + width)


class SmcDiagnostics(NamedTuple):
    """Per loop and tick (a named tuple: built on every tick of every loop, cheaper than a frozen dataclass)."""
    s: float            # S (or sigma for position), the sliding variable
    surface: float      # sigma including the integral term
    equivalent: float   # u_eq
    switching: float    # -K B(sigma)
    gain: float         # K
    integral: float


def _integrate(integral: float, s: float, dt: float, limit: int, b: float, bound: float = math.inf) -> float:
    # the switching term moves u against sign(s * b); freeze if that direction is saturated
    push = -1 if s * b > 0 else 1 if s * b < 0 else 0
    if limit != 0 and push == limit:
        return integral
    return max(-bound, min(bound, integral + s * dt))


def rate_smc(x: float, x_d: float, f: float, b: float, gains: SmcGains, integral: float, dt: float,
             x_d_dot: float = 0.0, limit: int = 0, disturbance: float = 0.0) -> tuple[float, float, SmcDiagnostics]:
    """Returns (command u, new integral, diagnostics).  ``disturbance``: the observer's estimate
    of d in x_dot = f + b u + d (0 for the seed laws)."""
    s = x - x_d
    ki = gains.integral_per_s
    surface = s + ki * integral
    u_eq = (x_d_dot - f - disturbance - ki * s) / b
    # K from eta scales with 1/|b|: an overestimated input gain (E too big) shrinks it, so
    # ``k_min`` keeps a floor in output units that does not rest on the model
    k = gains.k if gains.k is not None else max(gains.k_min, abs(gains.eta / b))
    # sign(b): the papers write |eta/b| with b > 0; a negative input gain (seed 001's sway with
    # Y_delta < 0 in our rudder convention) needs the push reversed to keep S S_dot < 0
    u_sw = -k * (1.0 if b > 0 else -1.0) * boundary(surface, gains.phi, gains.boundary)
    if ki > 0:
        new_integral = _integrate(integral, s, dt, limit, b) if abs(s) <= gains.phi else integral
    else:
        new_integral = 0.0
    return u_eq + u_sw, new_integral, SmcDiagnostics(s, surface, u_eq, u_sw, k, new_integral)


def position_smc(e: float, e_dot: float, f: float, b: float, g: PositionSmc, integral: float, dt: float,
                 limit: int = 0, disturbance: float = 0.0) -> tuple[float, float, SmcDiagnostics]:
    """Seed 002 distance SMC; e, e_dot along one axis; returns (u, new integral, diagnostics).
    ``disturbance``: the observer's estimate of d in e_ddot = f + b u + d (0: the seed law)."""
    e_dot = max(-g.max_speed_m_s, min(g.max_speed_m_s, e_dot)) if abs(e) > 2 * g.s11 * g.max_speed_m_s else e_dot
    sigma = g.s11 * e + g.s12 * e_dot + integral
    u_eq = -(g.s11 * e_dot + e + g.s12 * (f + disturbance)) / (g.s12 * b)
    k = g.k if g.k is not None else abs(g.eta / (g.s12 * b))
    u_sw = -k * (1.0 if b > 0 else -1.0) * boundary(sigma, g.alpha, "sigmoid")
    new_integral = _integrate(integral, e, dt, limit, b, g.integral_limit_m_s)
    return u_eq + u_sw, new_integral, SmcDiagnostics(e, sigma, u_eq, u_sw, k, new_integral)


def heading_to_yaw_rate(heading: float, heading_d: float, gain_per_s: float, max_rate: float,
                        integral: float = 0.0, integral_per_s: float = 0.0, dt: float = 0.0,
                        heading_d_rate: float = 0.0) -> tuple[float, float]:
    """Outer heading loop: a saturated PI yaw-rate set-point for the inner rate SMC, plus the
    set-point's own rate as feed-forward (a proportional loop alone lags a turning set-point by
    rate / gain: 4 deg at 3 deg/s and 0.8 /s).
    Returns (r_d, new integral of the heading error, rad s); |ki integral| <= max_rate."""
    e = wrap_pi(heading_d - heading)
    r = gain_per_s * e + integral_per_s * integral + heading_d_rate
    r_sat = max(-max_rate, min(max_rate, r))
    if integral_per_s > 0.0 and r_sat == r:
        bound = max_rate / integral_per_s
        integral = max(-bound, min(bound, integral + e * dt))
    return r_sat, integral
