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
from companion.control.disturbance import observe_with_rate, predict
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
    gains = SmcGains(eta=eta, phi=phi, law="seed")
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


@dataclass(frozen=True)
class ObserverState:
    """The robust variant's memory between ticks: per motion (surge, sway, yaw) the disturbance
    estimate, the last measurement and the model's rate with the inputs then applied."""
    estimate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    last: tuple[float, float, float] | None = None
    model_rate: tuple[float, float, float] = (0.0, 0.0, 0.0)


def seed001_robust(m: PhysicalModel, u: float, v: float, r: float, u_d: float, v_d: float, r_d: float,
                   eta: float, phi: float, state: ObserverState, dt: float,
                   bandwidth_rad_s: float) -> tuple[VirtualCommand, ObserverState]:
    """Eqs. (30)-(34) with the wind and wave forces estimated instead of known (law ``dob``,
    companion/control/disturbance.py; the virtual inputs have no lag and the measurements no
    noise, so the second-order observer that follows the wave force's rate is used): each
    motion's observer takes the residual of the same
    model the paper's law uses and the equivalent control cancels the estimate beside the
    model, which stays on the measurement as the paper has it (its sway-yaw coupling,
    Coriolis terms included, is cancelled exactly rather than left to the loop)."""
    vi = m.vehicle.virtual_inputs
    one_minus_h, t1 = 1.0 - vi.thrust_deduction, 1.0 / m.m11
    x = (u, v, r)
    if state.last is None:
        est, rates = state.estimate, state.rate
    else:
        pairs = [observe_with_rate(d, dr, xi, xp, mr, dt, bandwidth_rad_s)
                 for d, dr, xi, xp, mr in zip(state.estimate, state.rate, x, state.last, state.model_rate)]
        est, rates = tuple(p[0] for p in pairs), tuple(p[1] for p in pairs)
    # the residual is the mean over the last tick; the command acts over the next: one tick ahead
    ahead = tuple(predict(d, dr, dt) for d, dr in zip(est, rates))
    gains = SmcGains(eta=eta, phi=phi, law="dob")
    b_sway = m.t2 * vi.y_delta_n_rad + m.t3 * vi.n_delta_n_m_rad
    b_yaw = m.t4 * vi.y_delta_n_rad + m.t5 * vi.n_delta_n_m_rad
    v_now, n_now = m.sway_terms(u, v, r), m.yaw_terms(u, v, r)
    delta1, _, d2 = rate_smc(v, v_d, m.t2 * v_now + m.t3 * n_now, b_sway, gains, 0.0, 0.0, disturbance=ahead[1])
    delta2, _, d3 = rate_smc(r, r_d, m.t4 * v_now + m.t5 * n_now, b_yaw, gains, 0.0, 0.0, disturbance=ahead[2])
    clip_d = lambda d: max(-vi.max_delta_rad, min(vi.max_delta_rad, d))  # noqa: E731
    d1a, d2a = clip_d(delta1), clip_d(delta2)
    xdd = vi.x_delta_delta_n_rad2 * d2a ** 2
    u_surge = m.surge_terms(u, v, r) + xdd
    x_prop, _, d1 = rate_smc(u, u_d, t1 * u_surge, t1 * one_minus_h, gains, 0.0, 0.0, disturbance=ahead[0])
    xpa = max(-vi.max_thrust_n, min(vi.max_thrust_n, x_prop))
    model_rate = (t1 * (u_surge + one_minus_h * xpa),
                  m.t2 * v_now + m.t3 * n_now + b_sway * d1a,
                  m.t4 * v_now + m.t5 * n_now + b_yaw * d2a)
    return VirtualCommand(x_prop, delta1, delta2, d1, d2, d3), ObserverState(est, rates, x, model_rate)
