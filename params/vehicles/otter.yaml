# Not a seed vehicle: a 2 m catamaran USV like Maritime Robotics' Otter, to show the schema
# is general (coefficients after Fossen's PythonVehicleSimulator "otter" model, rounded).
name: otter
description: 2 m catamaran USV (Otter-like), two fixed propellers for skid steering
frame: boat
dofs: [surge, sway, yaw]
hull:
  length_m: 2.0
  beam_m: 1.08
  draft_m: 0.13
  source: Otter USV data sheet (2.0 x 1.08 m), draft at 80 kg
rigid_body:
  mass_kg: 80.0
  yaw_inertia_kg_m2: 20.0
  source: 55 kg hull + 25 kg payload; I_z = m (0.25 L)^2
added_mass:
  x_udot_kg: -8.0
  y_vdot_kg: -120.0
  n_rdot_kg_m2: -34.0
  source: REFERENCE.md section 5, Otter rules X_udot = -0.1 m, Y_vdot = -1.5 m, N_rdot = -1.7 I_z
damping:
  source: >
    Linear terms from time constants (surge 8.8 s from (m - X_udot)/X_u, sway and yaw 1 s);
    surge quadratic so two 48 N propellers give 3 m/s; quadratic yaw 10 N_r (REFERENCE.md).
  x_u_kg_s: -10.0
  x_abs_u_u_kg_m: -7.33
  y_v_kg_s: -200.0
  n_r_kg_m2_s: -54.0
  n_abs_r_r_kg_m2: -540.0
windage:
  frontal_area_m2: 0.4
  lateral_area_m2: 1.0
  source: hull sides, electronics box and antenna mast above water
wave_response:
  drift_coefficient: 0.2
  source: two slender hulls reflect little
battery:
  voltage_v: 14.8
  source: 4S battery pack
actuators:
  - name: left_propeller
    kind: thruster
    curve: linear
    max_forward_n: 48.0
    max_reverse_n: 37.0
    deadband_us: 20.0
    lag_s: 0.1
    x_m: -0.8
    y_m: -0.395
    servo_function: 73
    source: fixed propeller in the port hull
  - name: right_propeller
    kind: thruster
    curve: linear
    max_forward_n: 48.0
    max_reverse_n: 37.0
    deadband_us: 20.0
    lag_s: 0.1
    x_m: -0.8
    y_m: 0.395
    servo_function: 74
    source: fixed propeller in the starboard hull
