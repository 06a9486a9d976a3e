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
from dataclasses import dataclass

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
        """U_surge of seed 001 eq. (10) without wind and waves, plus seed 000's X_res and linear X_u."""
        d, rb, rs = self.vehicle.damping, self.vehicle.rigid_body, self.vehicle.restoring
        m = rb.mass_kg
        return (rs.surge_restoring_n + d.x_u_kg_s * u + d.x_abs_u_u_kg_m * abs(u) * u
                + (m + d.x_vr_kg) * v * r + (m * rb.x_g_m + d.x_rr_kg_m) * r * r)

    def sway_terms(self, u: float, v: float, r: float) -> float:
        """V_sway, seed 001 eq. (11)."""
        d, m = self.vehicle.damping, self.vehicle.rigid_body.mass_kg
        return (-(m - d.y_ur_kg) * u * r + d.y_uv_kg_m * u * v + d.y_abs_v_v_kg_m * abs(v) * v
                + d.y_abs_v_r_kg * abs(v) * r + d.y_v_kg_s * v + d.y_r_kg_m_s * r)

    def yaw_terms(self, u: float, v: float, r: float) -> float:
        """N_yaw, seed 001 eq. (12), plus N_r r and N_|r|r |r| r."""
        d, rb = self.vehicle.damping, self.vehicle.rigid_body
        return (-(rb.mass_kg * rb.x_g_m - d.n_ur_kg_m) * u * r + d.n_uv_kg * u * v + d.n_abs_v_v_kg * abs(v) * v
                + d.n_abs_v_r_kg_m * abs(v) * r + d.n_v_kg_m_s * v + d.n_r_kg_m2_s * r + d.n_abs_r_r_kg_m2 * abs(r) * r)

    def roll_terms(self, roll: float, p: float) -> float:
        """K_res + K_p p + K_|p|p |p| p, seed 000 eq. (2)."""
        d, rs = self.vehicle.damping, self.vehicle.restoring
        return -rs.roll_restoring_n_m * math.sin(roll) + d.k_p_kg_m2_s * p + d.k_abs_p_p_kg_m2 * abs(p) * p


@dataclass(frozen=True)
class FirstOrderModel:
    vehicle: IdentifiedVehicle

    @staticmethod
    def _axis_params(axis, command_sign: float) -> tuple[float, float]:
        if command_sign >= 0:
            return axis.e_positive_per_gain, axis.tau_positive_s
        return axis.e_negative_per_gain, axis.tau_negative_s

    def gain_and_tau(self, axis_name: str, command_sign: float) -> tuple[float, float]:
        return self._axis_params(getattr(self.vehicle, axis_name), command_sign)
