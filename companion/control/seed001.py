"""Seed 001's fully actuated SMC on its virtual inputs (X_prop, delta_1, delta_2), eqs. (30)-(34).

For reproducing the paper (``sitl evaluate``): S_1 = u - u_d, S_2 = v - v_d, S_3 = r - r_d,
    X_prop  = -U_surge/(1 - h) - |eta / (T_1 (1 - h))| sat(S_1/phi)                       (30)
    delta_1 = -(T_2 V_sway + T_3 N_yaw)/(T_2 Y_d + T_3 N_d) - |eta/(T_2 Y_d + T_3 N_d)| sat(S_2/phi)  (32)
    delta_2 = -(T_4 V_sway + T_5 N_yaw)/(T_4 Y_d + T_5 N_d) - |eta/(T_4 Y_d + T_5 N_d)| sat(S_3/phi)  (34)
``disturbance`` adds the wind and wave forces to U_surge, V_sway and N_yaw: the paper's
variant, where the controller knows them; pass zeros for the realistic one.  Pure.
"""
from __future__ import annotations

from dataclasses import dataclass

from companion.config.controller import SmcGains
from companion.control.smc import SmcDiagnostics, rate_smc
from companion.vehicle_model import PhysicalModel


@dataclass(frozen=True)
class VirtualCommand:
    x_prop_n: float
    delta1_rad: float
    delta2_rad: float
    surge: SmcDiagnostics
    sway: SmcDiagnostics
    yaw: SmcDiagnostics


def seed001_control(m: PhysicalModel, u: float, v: float, r: float, u_d: float, v_d: float, r_d: float,
                    eta: float, phi: float, disturbance=(0.0, 0.0, 0.0)) -> VirtualCommand:
    vi = m.vehicle.virtual_inputs
    one_minus_h = 1.0 - vi.thrust_deduction
    gains = SmcGains(eta=eta, phi=phi)
    v_sway = m.sway_terms(u, v, r) + disturbance[1]
    n_yaw = m.yaw_terms(u, v, r) + disturbance[2]
    b_sway = m.t2 * vi.y_delta_n_rad + m.t3 * vi.n_delta_n_m_rad
    delta1, _, d2 = rate_smc(v, v_d, m.t2 * v_sway + m.t3 * n_yaw, b_sway, gains, 0.0, 0.0)    # (32)
    b_yaw = m.t4 * vi.y_delta_n_rad + m.t5 * vi.n_delta_n_m_rad
    delta2, _, d3 = rate_smc(r, r_d, m.t4 * v_sway + m.t5 * n_yaw, b_yaw, gains, 0.0, 0.0)     # (34)
    # U_surge holds X_dd delta^2 of eq. (7): the delta_2 just computed (the plant's choice of delta)
    delta2_applied = max(-vi.max_delta_rad, min(vi.max_delta_rad, delta2))
    u_surge = m.surge_terms(u, v, r) + vi.x_delta_delta_n_rad2 * delta2_applied ** 2 + disturbance[0]
    t1 = 1.0 / m.m11
    x_prop, _, d1 = rate_smc(u, u_d, t1 * u_surge, t1 * one_minus_h, gains, 0.0, 0.0)          # (30)
    return VirtualCommand(x_prop, delta1, delta2, d1, d2, d3)
