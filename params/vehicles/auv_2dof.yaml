# Seed 000: torpedo AUV (Herlambang), surge and roll, eqs. (1)-(2).
name: auv_2dof
description: 18 kg, 1.6 m x 0.2 m torpedo AUV with one propeller and a roll actuator (surge + roll)
frame: sub
dofs: [surge, roll]
hull:
  length_m: 1.6
  beam_m: 0.2
  draft_m: 2.0
  source: seed 000 geometry; draft_m is the running depth of the hull centre (attenuates waves)
rigid_body:
  mass_kg: 18.0
  yaw_inertia_kg_m2: 3.9
  roll_inertia_kg_m2: 0.072
  source: >
    Mass 18 kg from the paper.  Buoyancy assumption: a 1.6 x 0.2 m prolate spheroid envelope
    displaces 34.3 kg of water, so an 18 kg vehicle cannot be a sealed hull; we assume
    free-flooding nose and tail sections and a sealed core of 17.6 L, trimmed neutrally
    buoyant (B = W = 176.5 N, no surge restoring force at level trim).  I_x = 2/5 m b^2
    (solid spheroid, b = 0.1 m); I_z = m (L^2 + D^2) / 20 kept for completeness (yaw is not a DOF).
added_mass:
  x_udot_kg: -0.93
  k_pdot_kg_m2: -0.0216
  source: >
    Lamb's k1 = 0.027 on the envelope's displaced mass rho (4/3 pi a b^2) = 34.3 kg
    (added mass depends on the envelope, not on the vehicle's weight); K_pdot = -0.3 I_x.
damping:
  source: >
    X_|u|u = -1/2 rho C_d pi b^2 with C_d 0.42 (REFERENCE.md section 5).  Roll: linear
    K_p = -2 zeta omega_n (I_x - K_pdot) with zeta 0.3, omega_n = sqrt(BG W / (I_x - K_pdot))
    = 6.14 rad/s; quadratic K_|p|p from four 0.005 m^2 fins at 0.13 m, C_d 1.2:
    -1/2 rho C_d A r^3 x 4.
  x_abs_u_u_kg_m: -6.76
  k_p_kg_m2_s: -0.345
  k_abs_p_p_kg_m2: -0.027
restoring:
  roll_restoring_n_m: 3.53
  surge_restoring_n: 0.0
  source: >
    K_res = -BG W sin(roll) with BG = 0.02 m (REFERENCE.md section 5) and W = 176.5 N;
    X_res = (W - B) sin(pitch) = 0 for the neutral, level vehicle.
battery:
  voltage_v: 12.0
  source: seed 000, 12 V DC motor
actuators:
  - name: propeller
    kind: thruster
    curve: linear
    max_forward_n: 25.0
    max_reverse_n: 12.0
    deadband_us: 25.0
    lag_s: 0.15
    servo_function: 33
    source: 3-blade 50 mm propeller on a 12 V motor; 25 N ahead gives a 1.9 m/s top speed (cruise 1.5)
  - name: roll_fins
    kind: roll_moment
    max_moment_n_m: 5.0
    lag_s: 0.1
    servo_function: 34
    source: differential stern fins / roll actuator (K_prop of eq. (2)); 5 N m exceeds BG W, so it can roll through
