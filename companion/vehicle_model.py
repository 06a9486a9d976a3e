"""The companion's own models of the vehicle, for equivalent control.

``PhysicalModel``: the hydrodynamic terms of seed 001 eqs. (10)-(12) (U_surge, V_sway,
N_yaw) and seed 000 eqs. (1)-(2) from the vehicle file, on the companion's velocity
estimate (the water's motion and the wind are unknown to it; what they do is a disturbance
the switching term and the integral must reject).  ``FirstOrderModel``: seed 002's
identified lag, rate_dot = (E g - rate) / tau.

Written independently of the simulator's plant on purpose: closed-loop tests then check
one implementation against the other.  Pure; no I/O.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from companion.config.identified import IdentifiedVehicle
from companion.config.vehicle import Vehicle


@dataclass(frozen=True)
class PhysicalModel:
    vehicle: Vehicle
    m11: float          # m - X_udot
    m22: float
    m23: float
    m32: float
    m33: float
    m44: float          # I_x - K_pdot
    t2: float
    t3: float
    t4: float
    t5: float
    # each term's coefficients, read out of the vehicle file once (the loops call the terms up to
    # 20 times a tick with the Smith predictor); the Coriolis and restoring ones with their signs
    _surge: tuple = field(init=False, repr=False, compare=False)
    _sway: tuple = field(init=False, repr=False, compare=False)
    _yaw: tuple = field(init=False, repr=False, compare=False)
    _roll: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        d, rb, rs = self.vehicle.damping, self.vehicle.rigid_body, self.vehicle.restoring
        m = rb.mass_kg
        coefficients = {
            "_surge": (rs.surge_restoring_n, d.x_u_kg_s, d.x_abs_u_u_kg_m, m + d.x_vr_kg, m * rb.x_g_m + d.x_rr_kg_m),
            "_sway": (-(m - d.y_ur_kg), d.y_uv_kg_m, d.y_abs_v_v_kg_m, d.y_abs_v_r_kg, d.y_v_kg_s, d.y_r_kg_m_s),
            "_yaw": (-(m * rb.x_g_m - d.n_ur_kg_m), d.n_uv_kg, d.n_abs_v_v_kg, d.n_abs_v_r_kg_m, d.n_v_kg_m_s,
                     d.n_r_kg_m2_s, d.n_abs_r_r_kg_m2),
            "_roll": (-rs.roll_restoring_n_m, d.k_p_kg_m2_s, d.k_abs_p_p_kg_m2)}
        for name, value in coefficients.items():
            object.__setattr__(self, name, value)

    @classmethod
    def from_vehicle(cls, v: Vehicle) -> "PhysicalModel":
        rb, am = v.rigid_body, v.added_mass
        m = rb.mass_kg
        m22, m23 = m - am.y_vdot_kg, m * rb.x_g_m - am.y_rdot_kg_m
        m32, m33 = m * rb.x_g_m - am.n_vdot_kg_m, rb.yaw_inertia_kg_m2 - am.n_rdot_kg_m2
        det = m22 * m33 - m23 * m32
        return cls(v, m - am.x_udot_kg, m22, m23, m32, m33, max(1e-9, rb.roll_inertia_kg_m2 - am.k_pdot_kg_m2),
                   m33 / det, -m23 / det, -m32 / det, m22 / det)

    def surge_terms(self, u: float, v: float, r: float) -> float:
        """U_surge of seed 001 eq. (10) without wind and waves, plus seed 000's X_res and linear X_u:
        X_res + X_u u + X_|u|u |u| u + (m + X_vr) v r + (m x_g + X_rr) r^2."""
        x_res, x_u, x_uu, x_vr, x_rr = self._surge
        return x_res + x_u * u + x_uu * abs(u) * u + x_vr * v * r + x_rr * r * r

    def sway_yaw_terms(self, u: float, v: float, r: float) -> tuple[float, float]:
        """(V_sway, N_yaw): seed 001 eq. (11),
            -(m - Y_ur) u r + Y_uv u v + Y_|v|v |v| v + Y_|v|r |v| r + Y_v v + Y_r r,
        and eq. (12) plus N_r r and N_|r|r |r| r,
            -(m x_g - N_ur) u r + N_uv u v + N_|v|v |v| v + N_|v|r |v| r + N_v v + N_r r + N_|r|r |r| r.
        Together: the sway and yaw loops, and the yaw rate's Smith predictor at each tick of its
        horizon, need both."""
        y_ur, y_uv, y_vv, y_vr, y_v, y_r = self._sway      # y_ur = -(m - Y_ur)
        n_ur, n_uv, n_vv, n_vr, n_v, n_r, n_rr = self._yaw   # n_ur = -(m x_g - N_ur)
        av = abs(v)
        return (y_ur * u * r + y_uv * u * v + y_vv * av * v + y_vr * av * r + y_v * v + y_r * r,
                n_ur * u * r + n_uv * u * v + n_vv * av * v + n_vr * av * r + n_v * v + n_r * r + n_rr * abs(r) * r)

    def sway_terms(self, u: float, v: float, r: float) -> float:
        """V_sway, seed 001 eq. (11) (``sway_yaw_terms``)."""
        return self.sway_yaw_terms(u, v, r)[0]

    def yaw_terms(self, u: float, v: float, r: float) -> float:
        """N_yaw, seed 001 eq. (12), plus N_r r and N_|r|r |r| r (``sway_yaw_terms``)."""
        return self.sway_yaw_terms(u, v, r)[1]

    def roll_terms(self, roll: float, p: float) -> float:
        """K_res + K_p p + K_|p|p |p| p, seed 000 eq. (2): -W BG sin(roll) + K_p p + K_|p|p |p| p."""
        k_res, k_p, k_pp = self._roll   # k_res = -(the restoring moment per unit sin(roll))
        return k_res * math.sin(roll) + k_p * p + k_pp * abs(p) * p


@dataclass(frozen=True)
class FirstOrderModel:
    vehicle: IdentifiedVehicle

    @staticmethod
    def _axis_params(axis, command_sign: float) -> tuple[float, float]:
        if command_sign >= 0:
            return axis.e_positive_per_gain, axis.tau_positive_s
        return axis.e_negative_per_gain, axis.tau_negative_s

    def gain_and_tau(self, axis_name: str, command_sign: float) -> tuple[float, float]:
        """E per gain and tau for a command of this sign.  With an ``e_curve`` (ahead only), the
        argument's size is read as the rate asked for (the surge loop passes its set-point
        speed): E is the curve's at the gain that gives that rate, so the feed-forward
        rate / E lands on the step-tested input for that speed."""
        axis = getattr(self.vehicle, axis_name)
        e, tau = self._axis_params(axis, command_sign)
        if command_sign > 0 and axis.e_curve:
            e = e_for_rate(tuple((p.gain, p.e_per_gain) for p in axis.e_curve), command_sign)
            if all(p.tau_s > 0 for p in axis.e_curve):
                # a quadratic-drag hull's tau falls with speed as E does (tau ~ E); the pair E / tau
                # (the acceleration per gain) is what the feed-forward and observer rest on
                tau = tau_at_gain(tuple((p.gain, p.tau_s) for p in axis.e_curve), command_sign / e)
        return e, tau

    def yaw_gain_and_tau(self, command_sign: float, surge_m_s: float) -> tuple[float, float]:
        """Yaw's E per gain and tau at this speed.  A rudder identified at cruise (``yaw.surge_gain``)
        is scaled as Nomoto's model scales with speed (Nomoto 1957; Fossen, Handbook of Marine
        Craft Hydrodynamics and Motion Control, 2011, sec. 7.2: K' = K L / U and T' = T U / L are
        the hull's constants): K grows and T falls in proportion to U, so the law asks for more
        rudder slower and less faster instead of the cruise's everywhere.  The ratio is held within
        RUDDER_SPEED_RATIO (no way on, a rudder does little; the law saturates rather than divide by
        nothing).  Thrusters (lateral, differential) turn the boat the same at any speed: as identified."""
        e, tau = self.gain_and_tau("yaw", command_sign)
        yaw, surge = self.vehicle.yaw, self.vehicle.surge
        if yaw.by != "rudder" or yaw.surge_gain <= 0.0 or not surge.e_curve:
            return e, tau
        u_id = rate_at_gain(tuple((p.gain, p.e_per_gain) for p in surge.e_curve), yaw.surge_gain)
        lo, hi = RUDDER_SPEED_RATIO
        k = min(hi, max(lo, abs(surge_m_s) / u_id)) if u_id > 0 else 1.0
        return e * k, tau / k


RUDDER_SPEED_RATIO = (0.25, 2.0)   # the speed / cruise ratio a rudder's E and tau are scaled by, held within


def rate_at_gain(curve: tuple[tuple[float, float], ...], gain: float) -> float:
    """The steady rate g E(g) at an input gain: linear between the tested gains (as ``e_for_rate``
    reads it back), like sqrt(g) below the first, E held beyond the last.  Pure."""
    g0, e0 = curve[0]
    if gain <= g0:
        return g0 * e0 * math.sqrt(max(0.0, gain) / g0)
    for (ga, ea), (gb, eb) in zip(curve, curve[1:]):
        if gain <= gb:
            return ga * ea + (gain - ga) / (gb - ga) * (gb * eb - ga * ea)
    return gain * curve[-1][1]


# below the lowest tested gain the curve goes on as rate ~ sqrt(gain) (quadratic drag), which
# makes E grow without bound as the rate goes to 0: held at this multiple of the lowest point's E
E_BELOW_CURVE_MAX_FACTOR = 2.0


def tau_at_gain(curve: tuple[tuple[float, float], ...], gain: float) -> float:
    """Time constant at an input gain: linear between the tested gains, held beyond.  Pure."""
    if gain <= curve[0][0]:
        return curve[0][1]
    for (ga, ta), (gb, tb) in zip(curve, curve[1:]):
        if gain <= gb:
            return ta + (gain - ga) / (gb - ga) * (tb - ta)
    return curve[-1][1]


def e_for_rate(curve: tuple[tuple[float, float], ...], rate: float) -> float:
    """E per gain at the input gain g where g E(g) = rate.  The steady rate g E(g) is
    interpolated linearly between the tested gains (ascending; kept non-decreasing, so one
    gain answers each rate), goes like sqrt(g) below the first (quadratic drag), and E is held
    beyond the last.  Pure."""
    gains = [g for g, _ in curve]
    rates: list[float] = []
    for g, e in curve:
        rates.append(max(g * e, rates[-1] if rates else 0.0))
    g0, e0 = curve[0]
    if rate <= rates[0]:
        g = g0 * (rate / rates[0]) ** 2
        return min(E_BELOW_CURVE_MAX_FACTOR * e0, rate / g) if g > 0 else E_BELOW_CURVE_MAX_FACTOR * e0
    for ga, gb, ra, rb in zip(gains, gains[1:], rates, rates[1:]):
        if rate <= rb and rb > ra:
            return rate / (ga + (rate - ra) / (rb - ra) * (gb - ga))
    return curve[-1][1]
