# Seed 001: the "Touristant" 4 m tourist ASV (Nurhadi et al.), surge/sway/yaw, eqs. (7)-(9).
# The paper gives no coefficients; every number below is derived from the stated hull
# (L 4.12 m, B 1.625 m, depth 1.027 m, draft 0.3 m) with the formulas named in `source`.
name: touristant
description: 4.12 m x 1.625 m tourist boat, outboard propeller + one rudder; the paper's virtual inputs too
frame: boat
dofs: [surge, sway, yaw]
hull:
  length_m: 4.12
  beam_m: 1.625
  draft_m: 0.3
  source: seed 001 vehicle data
rigid_body:
  mass_kg: 926.4
  yaw_inertia_kg_m2: 982.8
  x_g_m: 0.0
  source: >
    m = rho L B T Cb with Cb = 0.45 (a hard-chine planing-type hull, our assumption) and
    rho 1025 kg/m^3; I_z = m (0.25 L)^2 (radius of gyration a quarter length); CG amidships.
added_mass:
  x_udot_kg: -92.6
  y_vdot_kg: -1389.6
  y_rdot_kg_m: 0.0
  n_vdot_kg_m: 0.0
  n_rdot_kg_m2: -1670.8
  source: >
    Small-craft rules of REFERENCE.md section 5: X_udot = -0.1 m, Y_vdot = -1.5 m,
    N_rdot = -1.7 I_z; Y_rdot = N_vdot = 0 for a fore-aft symmetric added-mass distribution.
damping:
  source: >
    Exactly the terms of seed 001 eqs. (7)-(9), no more (so n_abs_r_r and the linear
    x_u/y_v/n_r terms are 0, and like the paper's model the hull has no yaw damping at rest).
    Surge: X_|u|u = -(1-h) T_max / U_max^2 with T_max 1500 N, h 0.1, top speed 6 m/s.
    Added-mass Coriolis (Fossen): X_vr = -Y_vdot, X_rr = -Y_rdot = 0.
    Linear lift (Clarke 1982 regressions, prime system 1/2 rho L^n): Y'_v = -0.0329,
    Y'_r = 0.0011, N'_v = -0.0112, N'_r = -0.0040, plus the outboard leg/skeg as a fin at
    x = -2.0 m (0.15 m^2, C_L_alpha 3): Y_uv = -286 - 231, Y_ur = 39 + 461, N_uv = -403 + 461,
    N_ur = -591 - 923.  Without the skeg Clarke's values make the hull straight-line unstable.
    Cross-flow drag, strip theory with C_D 0.8 on the draft, centre of lateral area 0.2 m aft:
    Y_|v|v = -1/2 rho T C_D L, Y_|v|r = -rho T C_D L x_c, N_|v|v = -1/2 rho T C_D L x_c,
    N_|v|r = -rho T C_D (L^3/12 + L x_c^2).
  x_abs_u_u_kg_m: -37.5
  x_vr_kg: 1389.6
  x_rr_kg_m: 0.0
  y_abs_v_v_kg_m: -506.8
  y_ur_kg: 500.4
  y_uv_kg_m: -516.8
  y_abs_v_r_kg: 202.7
  n_abs_v_v_kg: 101.4
  n_ur_kg_m: -1513.8
  n_uv_kg: 58.4
  n_abs_v_r_kg_m: -1474.2
windage:
  frontal_area_m2: 2.2
  lateral_area_m2: 5.0
  c_x: 0.5
  c_y: 0.7
  c_n: 0.08
  source: >
    Freeboard (depth - draft = 0.73 m) times beam and length, plus a 1 m^2 / 2 m^2 canopy;
    coefficients of REFERENCE.md section 4 (symmetric-hull model).
wave_response:
  drift_coefficient: 0.3
  source: reflection coefficient R ~ 0.55 for a 4 m hull in short waves (R^2 = 0.3)
battery:
  voltage_v: 12.0
  source: starting battery of the outboard; the propeller curve below is not voltage-scaled
actuators:
  - name: propeller
    kind: thruster
    curve: linear
    max_forward_n: 1500.0
    max_reverse_n: 700.0
    deadband_us: 25.0
    lag_s: 0.5
    thrust_deduction: 0.1
    x_m: -2.0
    servo_function: 70
    source: 15 hp outboard, bollard thrust ~1.5 kN ahead, about half astern; engine lag 0.5 s
  - name: rudder
    kind: rudder
    x_m: -2.1
    area_m2: 0.06
    lift_slope_per_rad: 2.5
    drag_coefficient_per_rad2: 1.0
    max_angle_deg: 35.0
    max_rate_deg_s: 30.0
    servo_function: 26
    source: a 0.06 m^2 spade rudder aft; lift and drag scale with u_r|u_r|
virtual_inputs:
  thrust_deduction: 0.1
  y_delta_n_rad: -1626.7
  n_delta_n_m_rad: 3416.0
  x_delta_delta_n_rad2: -650.7
  max_thrust_n: 5000.0
  max_delta_rad: 10.0
  source: >
    Seed 001's fully actuated form: Y_delta, N_delta and X_delta_delta are the rudder above
    at the paper's design speed 4.6 m/s (1/2 rho A C U^2, N_delta = x_R Y_delta).  The
    virtual deltas are not real rudder angles (the paper's set-points need more than any
    rudder gives), hence the wide limits.
