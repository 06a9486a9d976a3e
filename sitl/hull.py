"""Rigid-body and hydrodynamic model: coefficients and the state derivative.

Surge/sway/yaw follow seed 001 eqs. (7)-(9) term by term, roll follows seed 000 eq. (2),
surge restoring seed 000 eq. (1).  Hydrodynamic terms act on the velocity relative to the
water (nu_r = nu - nu_current); rigid-body Coriolis terms act on the ground velocity.
The sway/yaw mass matrix is inverted once (seed 001 eqs. (16)-(18), T_2..T_5).

``derivative`` is written with plain arithmetic and ``abs`` so that the same code steps one
vehicle on Python floats (``math``) and N vehicles on numpy arrays (``numpy``): the batch
and the single path cannot drift apart.
"""
from __future__ import annotations

from companion.config.vehicle import Vehicle
from companion.frames import RHO_AIR_KG_M3

# Names of the per-vehicle numbers ``derivative`` reads (floats, or arrays of shape (N,)).
COEFFICIENT_NAMES = (
    "mass", "x_g", "inv_m11", "t2", "t3", "t4", "t5", "inv_m44",
    "x_res", "x_u", "x_uu", "x_vr", "x_rr",
    "y_v", "y_vv", "y_ur", "y_uv", "y_vr", "y_r",
    "n_v", "n_vv", "n_ur", "n_uv", "n_vr", "n_r", "n_rr",
    "k_res", "k_p", "k_pp",
    "wind_x", "wind_y", "wind_n",
)


def sway_yaw_mass(vehicle: Vehicle) -> tuple[float, float, float, float]:
    """[[m - Y_vdot, m x_G - Y_rdot], [m x_G - N_vdot, I_z - N_rdot]] (seed 001 eqs. (8)-(9))."""
    rb, am = vehicle.rigid_body, vehicle.added_mass
    m22 = rb.mass_kg - am.y_vdot_kg
    m23 = rb.mass_kg * rb.x_g_m - am.y_rdot_kg_m
    m32 = rb.mass_kg * rb.x_g_m - am.n_vdot_kg_m
    m33 = rb.yaw_inertia_kg_m2 - am.n_rdot_kg_m2
    return m22, m23, m32, m33


def hull_coefficients(vehicle: Vehicle) -> dict[str, float]:
    rb, am, d, rs, w = vehicle.rigid_body, vehicle.added_mass, vehicle.damping, vehicle.restoring, vehicle.windage
    has = {dof: (dof in vehicle.dofs) for dof in ("surge", "sway", "yaw", "roll")}
    m22, m23, m32, m33 = sway_yaw_mass(vehicle)
    if has["sway"] and has["yaw"]:
        det = m22 * m33 - m23 * m32
        t2, t3, t4, t5 = m33 / det, -m23 / det, -m32 / det, m22 / det
    else:  # a missing DOF is held at zero: its row and column drop out of the mass matrix
        t2 = 1.0 / m22 if has["sway"] else 0.0
        t5 = 1.0 / m33 if has["yaw"] else 0.0
        t3 = t4 = 0.0
    inv_m44 = 1.0 / (rb.roll_inertia_kg_m2 - am.k_pdot_kg_m2) if has["roll"] else 0.0
    # tau_wind = 1/2 rho_a V_rw^2 [C_X A_F, C_Y A_L, C_N A_L L_oa] (REFERENCE.md section 4)
    half_rho_a = 0.5 * RHO_AIR_KG_M3
    return {
        "mass": rb.mass_kg, "x_g": rb.x_g_m,
        "inv_m11": 1.0 / (rb.mass_kg - am.x_udot_kg),
        "t2": t2, "t3": t3, "t4": t4, "t5": t5, "inv_m44": inv_m44,
        "x_res": rs.surge_restoring_n, "x_u": d.x_u_kg_s, "x_uu": d.x_abs_u_u_kg_m,
        "x_vr": d.x_vr_kg, "x_rr": d.x_rr_kg_m,
        "y_v": d.y_v_kg_s, "y_vv": d.y_abs_v_v_kg_m, "y_ur": d.y_ur_kg, "y_uv": d.y_uv_kg_m,
        "y_vr": d.y_abs_v_r_kg, "y_r": d.y_r_kg_m_s,
        "n_v": d.n_v_kg_m_s, "n_vv": d.n_abs_v_v_kg, "n_ur": d.n_ur_kg_m, "n_uv": d.n_uv_kg,
        "n_vr": d.n_abs_v_r_kg_m, "n_r": d.n_r_kg_m2_s, "n_rr": d.n_abs_r_r_kg_m2,
        "k_res": rs.roll_restoring_n_m, "k_p": d.k_p_kg_m2_s, "k_pp": d.k_abs_p_p_kg_m2,
        "wind_x": -half_rho_a * w.c_x * w.frontal_area_m2,
        "wind_y": half_rho_a * w.c_y * w.lateral_area_m2,
        "wind_n": half_rho_a * w.c_n * w.lateral_area_m2 * vehicle.hull.length_m * 2.0,  # sin 2g = 2 sin g cos g
    }


def wind_force(u, v, cos_heading, sin_heading, wind_n, wind_e, c):
    """Wind force and moment in body axes from the relative wind (REFERENCE.md section 4).

    gamma = -atan2(v_rw, u_rw) (Fossen): a head wind has cos gamma = 1 and C_X = -c_x cos gamma
    pushes astern; wind from starboard has sin gamma = -1 and pushes to port.
    """
    urw = u - (cos_heading * wind_n + sin_heading * wind_e)
    vrw = v - (-sin_heading * wind_n + cos_heading * wind_e)
    vrw2 = urw * urw + vrw * vrw
    vrw_abs = vrw2 ** 0.5 + 1e-12
    cos_g, sin_g = urw / vrw_abs, -vrw / vrw_abs
    return c["wind_x"] * vrw2 * cos_g, c["wind_y"] * vrw2 * sin_g, c["wind_n"] * vrw2 * sin_g * cos_g


def derivative(x, c, f, xp):
    """d state / dt.

    x: the 8 state components (``companion.frames``); c: coefficients (``hull_coefficients``);
    f: forcing held over the step, a mapping with body forces ``X, Y, N, K`` of the thrusters,
    ``rud_x, rud_y, rud_n`` (rudder force per u_r|u_r|), wave forces ``wave_x, wave_y, wave_n``
    and NED vectors ``cur_n, cur_e`` (current) and ``wind_n, wind_e`` (air velocity);
    xp: ``math`` or ``numpy``.
    """
    psi, phi, u, v, r, p = x[2], x[3], x[4], x[5], x[6], x[7]
    cpsi, spsi = xp.cos(psi), xp.sin(psi)
    ur = u - (cpsi * f["cur_n"] + spsi * f["cur_e"])
    vr = v - (-spsi * f["cur_n"] + cpsi * f["cur_e"])
    wx, wy, wn = wind_force(u, v, cpsi, spsi, f["wind_n"], f["wind_e"], c)
    m, x_g = c["mass"], c["x_g"]
    abs_ur, abs_vr, abs_r = abs(ur), abs(vr), abs(r)
    rud = ur * abs_ur
    # seed 001 eq. (7); (m + X_vr) v r is split into rigid m v r and hydrodynamic X_vr v_r r
    fx = (c["x_res"] + c["x_u"] * ur + c["x_uu"] * abs_ur * ur + c["x_vr"] * vr * r + c["x_rr"] * r * r
          + m * v * r + m * x_g * r * r
          + f["X"] + f["rud_x"] * rud + f["wave_x"] + wx)
    # seed 001 eq. (8)
    fy = (c["y_v"] * vr + c["y_vv"] * abs_vr * vr + c["y_ur"] * ur * r + c["y_uv"] * ur * vr
          + c["y_vr"] * abs_vr * r + c["y_r"] * r
          - m * u * r
          + f["Y"] + f["rud_y"] * rud + f["wave_y"] + wy)
    # seed 001 eq. (9), plus N_r r and N_|r|r |r| r for hulls that need damping at rest
    fn = (c["n_v"] * vr + c["n_vv"] * abs_vr * vr + c["n_ur"] * ur * r + c["n_uv"] * ur * vr
          + c["n_vr"] * abs_vr * r + c["n_r"] * r + c["n_rr"] * abs_r * r
          - m * x_g * u * r
          + f["N"] + f["rud_n"] * rud + f["wave_n"] + wn)
    # seed 000 eq. (2): K_res = -BG W sin(phi)
    fk = -c["k_res"] * xp.sin(phi) + c["k_p"] * p + c["k_pp"] * abs(p) * p + f["K"]
    return (
        cpsi * u - spsi * v,
        spsi * u + cpsi * v,
        r,
        p,
        c["inv_m11"] * fx,
        c["t2"] * fy + c["t3"] * fn,
        c["t4"] * fy + c["t5"] * fn,
        c["inv_m44"] * fk,
    )


def rk4_step(x, c, f, dt, xp):
    """One classical Runge-Kutta step with the forcing ``f`` held over the step."""
    k1 = derivative(x, c, f, xp)
    h2 = 0.5 * dt
    k2 = derivative([xi + h2 * ki for xi, ki in zip(x, k1)], c, f, xp)
    k3 = derivative([xi + h2 * ki for xi, ki in zip(x, k2)], c, f, xp)
    k4 = derivative([xi + dt * ki for xi, ki in zip(x, k3)], c, f, xp)
    h6 = dt / 6.0
    return [xi + h6 * (a + 2.0 * b + 2.0 * cc + d) for xi, a, b, cc, d in zip(x, k1, k2, k3, k4)]
