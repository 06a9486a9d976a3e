# Seed 002: the micro-ASV, a surfboard hull with two main T200 thrusters and one bow T200.
# Tuned so that step tests identified with eqs. (7)-(8) land on Tables 2-4 (see `source`).
name: mu_asv
description: 45 kg, 1.95 m surfboard ASV, two main T200 thrusters and a bow T200 (surge/sway/yaw)
frame: boat
dofs: [surge, sway, yaw]
hull:
  length_m: 1.95
  beam_m: 0.53
  draft_m: 0.06
  source: seed 002 Table 1 (1950 x 530 mm); draft from 45 kg over a 0.75 waterplane coefficient
rigid_body:
  mass_kg: 45.0
  yaw_inertia_kg_m2: 4.05
  source: >
    45 kg (seed 002).  Most of the mass sits in the pressure container and battery under
    the middle of the board, so the radius of gyration is taken as 0.3 m: I_z = m 0.3^2.
added_mass:
  x_udot_kg: -4.5
  y_vdot_kg: -11.3
  n_rdot_kg_m2: -3.58
  source: >
    X_udot = -0.1 m (REFERENCE.md section 5).  Sway and yaw from strip theory of a flat plate
    of draft T: Y_vdot = -rho pi T^2 / 2 L, N_rdot = -rho pi T^2 / 2 L^3 / 12.
damping:
  source: >
    Calibrated to seed 002's step tests (scripts: tests/sitl/test_mu_asv_identification.py):
    surge is pure quadratic drag, so with the T200 curve the identified E grows like
    sqrt(thrust) as in Table 2; yaw is quadratic with a small linear part.  Sway from a 1 s
    time constant and cross-flow drag (C_D 1.0 on the draft, plus the fins).  Cross terms
    are neglected: the paper identifies surge and yaw as decoupled first-order systems.
  x_abs_u_u_kg_m: -40.0
  y_v_kg_s: -56.3
  y_abs_v_v_kg_m: -60.0
  n_r_kg_m2_s: -0.5
  n_abs_r_r_kg_m2: -3.9
windage:
  frontal_area_m2: 0.15
  lateral_area_m2: 0.45
  source: board edge, mast and antenna box above water; default coefficients
wave_response:
  drift_coefficient: 0.1
  source: a thin, light board reflects little (R ~ 0.3)
battery:
  voltage_v: 14.8
  source: 4S Li-ion thruster battery
actuators:
  - name: main_port
    kind: thruster
    curve: t200
    x_m: -0.8
    y_m: -0.2
    lag_s: 13.6
    servo_function: 73
    source: >
      T200.  lag_s is not the motor's (0.05-0.15 s) but the whole main drive's: Table 2's
      surge time constant of ~10 s is 9 s longer than this hull's own, and the paper's
      drive ramps its command; we model that as a first-order lag on thrust.
  - name: main_starboard
    kind: thruster
    curve: t200
    x_m: -0.8
    y_m: 0.2
    lag_s: 13.6
    servo_function: 74
    source: as main_port
  - name: bow
    kind: thruster
    curve: t200
    x_m: 0.85
    azimuth_deg: 90.0
    lag_s: 0.3
    servo_function: 54
    source: >
      T200 in a transverse tunnel, forward thrust pushes the bow to starboard; the weaker
      reverse side of the T200 gives Tables 3-4's port/starboard asymmetry.  Driven by RC
      channel 4 passthrough (SERVO3_FUNCTION 54 = RCIN4) on ArduPilot Rover.
